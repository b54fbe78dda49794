#pragma once
// Internal to identify/ (not installed): the columns a reader hands to lab_data.cpp's
// checks, and the text helpers the readers share (lab_text.cpp, lab_h5.cpp, lab_data.cpp).

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "shakearray/identify/lab_data.hpp"

namespace shakearray::identify::detail {

struct Columns {
  std::vector<std::string> names, units;  // units: "" where the file states none
  std::vector<std::vector<double>> values;
  std::vector<bool> text;  // a column of text (events, comments): names only, no values
  std::size_t first_data_line = 0;  // 1-based, for messages (0: not a text file)
  std::vector<std::size_t> line_of;  // the line of each sample, where rows are not contiguous (LVM segments)
  // What the file's header states (0 / empty: nothing).
  std::vector<std::pair<std::string, std::string>> header;  // key (as written), value
  double header_dt_s = 0.0;        // a sampling interval (or 1 / a sampling rate)
  std::string header_dt_key;       // the header line it came from, for the record's time_source
  std::size_t header_count = 0;    // a sample count, checked against the rows
  std::vector<std::string> notes;  // what the reader did that a user should know
};

[[nodiscard]] std::string lower(std::string_view s);
/// Blanks off both ends, then one pair of surrounding double quotes.
[[nodiscard]] std::string trim(std::string_view s);
[[nodiscard]] bool parse_double(std::string_view s, double* v);
[[nodiscard]] std::string fmt(double v);
[[nodiscard]] std::string sample_at(std::size_t i, const Columns& c);

/// A column's unit written in its name: "Displacement (mm)", "Force [kN]", "Time, s"
/// gives ("Displacement", "mm") when the bracket parses as a unit (or as seconds), else the
/// name whole and "".
[[nodiscard]] std::pair<std::string, std::string> name_and_unit(const std::string& name);
/// A time unit's length in seconds ("s", "sec", "seconds": 1; "ms", "msec": 1e-3;
/// "us": 1e-6; "min": 60), or 0 if it is not one.
[[nodiscard]] double seconds_per(std::string_view unit);

[[nodiscard]] Columns parse_csv(std::string_view text, const std::string& file);
/// Text exports with a header block (MTS DAQ, MTS 793, TestSuite, generic): lab_data.hpp.
[[nodiscard]] Columns parse_export(std::string_view text, const std::string& file);
[[nodiscard]] Columns parse_lvm(std::string_view text, const std::string& file);
/// HDF5 datasets by path (lab_h5.cpp); `wanted` the channels' and the time's paths.
[[nodiscard]] Columns read_h5(const LabDataSpec& spec, const std::vector<std::string>& wanted, const std::string& file);

}  // namespace shakearray::identify::detail
