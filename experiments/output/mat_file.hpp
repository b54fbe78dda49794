#pragma once
// MATLAB v7.3 files (HDF5 inside) through libmatio, for `--format mat` (docs/cli.md): the
// same data as a command's CSV and JSON, loadable in one call (`load('simulate.mat')`) in
// MATLAB and in Octave.
//
// The conventions, the same in every file, chosen so that Octave's loader, which reads
// MATLAB v7.3's numbers, text and structs but not its cell arrays, loads all of it:
//   - a table of numbers (a time history, a frequency response, a suite's results) is a
//     matrix `data` with one column per CSV column, and `channels`, an M x L char matrix
//     of the CSV header's names as they are ("table1.acceleration_m_s2"), one a row padded
//     with spaces (as MATLAB's char({...}) pads: cellstr(channels) gives them back), with
//     `units`, the M units likewise (the unit a name ends in: "m/s^2"; blank for none);
//     complex columns are complex;
//   - a JSON document (metrics.json, fit.json, ...) is a struct of the same shape: an
//     object a struct, a number a double, a string a char row, true/false a logical, null
//     an empty double; an array of numbers (null NaN) or of logicals a row vector, of
//     strings a char matrix (null a blank row), of equal-length number arrays a matrix (an
//     element a row), of objects a struct of columns (a field per key, an element a row of
//     each: as table2struct(T, 'ToScalar', true) gives; a key an element lacks is null
//     there), any other a struct of item1 ... itemN.
//     A key that is not a MATLAB name (it must start with a letter, then letters, digits
//     and underscores, at most 63 of them) has every other character replaced by '_' and
//     a leading "x" where it starts otherwise; the file's `renamed` struct lists them, row
//     k of `renamed.key` renamed to row k of `renamed.field`.
// Octave's loader gives char as its uint16 codes (char() turns them back into text) and an
// empty array as a uint64 pair of its dimensions; MATLAB reads all of it as written.
// A file is written in the output's staging folder (output.hpp) or under a temporary name
// and renamed, so a half-written file never looks like a result.

#include <Eigen/Dense>
#include <complex>
#include <filesystem>
#include "shakearray/core/time_history.hpp"
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace shakearray {

class MatFile {
 public:
  /// Creates `path` (v7.3); std::runtime_error naming it if libmatio cannot.
  explicit MatFile(const std::filesystem::path& path);
  ~MatFile();
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;

  /// A rows x cols real matrix from column-major values.
  void matrix(const std::string& name, std::size_t rows, std::size_t cols, std::span<const double> column_major);
  /// A rows x cols complex matrix from column-major values.
  void complex_matrix(const std::string& name, std::size_t rows, std::size_t cols,
                      std::span<const std::complex<double>> column_major);
  /// An n x L char matrix, one text a row padded with spaces.
  void texts(const std::string& name, const std::vector<std::string>& values);
  /// A char row.
  void text(const std::string& name, const std::string& value);
  /// A JSON document as a struct (above); the renamed keys go into `renamed` at close().
  void json(const std::string& name, const nlohmann::json& value);
  /// Rows appended to the rows x width matrix `name` (created by the first call), from
  /// row-major values: a time history written as it comes.
  void append_rows(const std::string& name, std::size_t width, std::span<const double> row_major);
  /// Writes what is pending and closes; std::runtime_error naming the file on a failure.
  void close();
  /// A libmatio variable (matvar_t*) written under `name` and freed: what the writers
  /// above do, for a shape they do not make.
  void write_var(void* var, const std::string& name);

 private:
  std::filesystem::path path_;
  void* mat_ = nullptr;
  std::vector<std::pair<std::string, std::string>> renamed_;
  std::vector<double> scratch_;
};

/// A run's rows into `file` as they come, every `decimation`-th row as time_history.csv
/// takes them: `data` (rows x (1 + channels), t_s first, as the CSV's columns), and at end()
/// `channels` and `units`. The file stays open (its owner adds the run's metrics, then
/// closes it).
class MatHistorySink final : public RunSink {
 public:
  MatHistorySink(MatFile& file, int decimation) : file_(file), decimation_(static_cast<std::size_t>(decimation)) {}
  void begin(const std::vector<std::string>& channels, double fs_hz, int n_tables, std::size_t max_rows) override;
  void write(const double* rows, std::size_t n_rows) override;
  void end() override;

 private:
  void flush();
  MatFile& file_;
  std::size_t decimation_, width_ = 0, row_ = 0;
  double fs_ = 0.0;
  std::vector<std::string> names_;
  std::vector<double> pending_;  // rows of 1 + width_ values
  bool written_ = false;
};

/// A table of real columns as a CSV holds it: `data` (rows x columns), `channels` (the
/// names) and `units` (unit_of_column of each).
void write_table(MatFile& file, const std::vector<std::string>& names, const std::vector<std::vector<double>>& columns);

/// A suite's results.csv as a struct `results` of its columns: a column of numbers (empty
/// fields NaN) a double column vector, any other a char matrix of its texts (a row each).
void write_suite_results(MatFile& file, const std::vector<std::string>& header,
                         const std::vector<std::vector<std::string>>& rows);

/// A frequency response as freq's CSV holds it: `f_hz` (F x 1), `H` (F x K complex, one
/// column per CSV column pair), `channels` (the K names, "H11" ...).
void write_frequency_response(MatFile& file, const std::vector<double>& f_hz,
                              const std::vector<std::string>& names,
                              const std::vector<std::vector<std::complex<double>>>& columns);

/// A state space: `A`, `B`, `C`, `D`, and `states`, `inputs`, `outputs` (names) with
/// `state_units`, `input_units`, `output_units`, so that ss(A, B, C, D) rebuilds it.
void write_state_space(MatFile& file, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                       const Eigen::MatrixXd& D, const std::vector<std::pair<std::string, std::string>>& states,
                       const std::vector<std::pair<std::string, std::string>>& inputs,
                       const std::vector<std::pair<std::string, std::string>>& outputs);

/// The unit a CSV column's name ends in ("t_s" -> "s", "x.acceleration_m_s2" -> "m/s^2",
/// "h11_re" -> ""): the suffixes this project's names use.
[[nodiscard]] std::string unit_of_column(const std::string& name);

/// A MATLAB field name for a JSON key (above).
[[nodiscard]] std::string matlab_name(const std::string& key);

}  // namespace shakearray
