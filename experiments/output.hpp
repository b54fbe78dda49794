#pragma once
// Writing results: an output folder that appears only when complete, and the CSV and JSON
// writers every run uses. Computing happens elsewhere (run.hpp, paper.hpp); these only
// write.
//
// StagedOutput: everything is written into a staging folder beside the target;
// commit() swaps it into place. If the run fails (the object is destroyed uncommitted)
// the staging folder is removed and any earlier result at the target is left untouched.

#include <cmath>
#include <complex>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "shakearray/experiments/run.hpp"

namespace shakearray {

class StagedOutput {
 public:
  explicit StagedOutput(std::filesystem::path target);
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  /// Path of `name` inside the staging folder.
  [[nodiscard]] std::filesystem::path file(const std::string& name) const { return staging_ / name; }
  [[nodiscard]] const std::filesystem::path& staging() const noexcept { return staging_; }
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }
  void commit();

 private:
  std::filesystem::path target_, staging_;
  bool committed_ = false;
};

/// Writes text to a file, throwing std::runtime_error naming the file on failure.
void write_text(const std::filesystem::path& path, const std::string& text);

/// A named complex curve on a frequency grid; written as PREFIX_re, PREFIX_im.
struct ComplexColumn {
  std::string prefix;
  std::vector<std::complex<double>> values;
};

/// CSV with the given header names and one column per vector (equal lengths), every
/// `step`-th row: the first column as %.7g, the others as %.7e.
void write_real_csv(const std::filesystem::path& path, const std::vector<std::string>& names,
                    const std::vector<std::vector<double>>& columns, std::size_t step = 1);

/// CSV with f_hz then PREFIX_re, PREFIX_im for each column, 10 significant digits.
void write_complex_csv(const std::filesystem::path& path, const std::vector<double>& f_hz,
                       const std::vector<ComplexColumn>& columns);

/// printf-style formatting of one number, e.g. format_number(3.14159, "%.2f") == "3.14".
[[nodiscard]] std::string format_number(double v, const char* fmt);

/// 20 log10 |h|.
[[nodiscard]] inline double db(std::complex<double> h) { return 20.0 * std::log10(std::abs(h)); }

/// t_s then every channel of the log, every `decimation`-th sample.
void write_time_history_csv(const std::filesystem::path& path, const TimeHistory& log, int decimation);

/// metrics.json of a run: status, record, reference, per-table tracking, synchronization.
[[nodiscard]] nlohmann::json metrics_json(const SimulationRun& run);

}  // namespace shakearray
