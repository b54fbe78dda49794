#pragma once
// Reading back the .mat files of `--format mat` in the tests, through libmatio.
#include <gtest/gtest.h>
#include <matio.h>

#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace shakearray::testing {

/// A char variable's text (v7.3 stores UTF-16 code units).
inline std::string text_of(const matvar_t* v) {
  EXPECT_EQ(v->class_type, MAT_C_CHAR);
  const auto n = v->dims[0] * v->dims[1];
  std::string s;
  if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
    for (std::size_t k = 0; k < n; ++k) s += static_cast<char>(static_cast<const std::uint16_t*>(v->data)[k]);
  } else {
    s.assign(static_cast<const char*>(v->data), n);
  }
  return s;
}

/// A char matrix's rows (one text a row, padded with spaces), the padding trimmed.
inline std::vector<std::string> rows_of(const matvar_t* v) {
  std::vector<std::string> out;
  if (!v || v->class_type != MAT_C_CHAR) return out;
  const std::size_t rows = v->dims[0], cols = v->dims[1];
  const std::string all = text_of(v);  // column-major
  for (std::size_t r = 0; r < rows; ++r) {
    std::string s;
    for (std::size_t c = 0; c < cols; ++c) s += all[c * rows + r];
    s.erase(s.find_last_not_of(' ') + 1);
    out.push_back(s);
  }
  return out;
}

/// A CSV of the project's numeric outputs (no quoted fields; a suite's results.csv, which
/// has them, is read_suite_table's): its header's names, then each row's fields.
struct SplitCsv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
inline SplitCsv split_csv(const std::string& text) {
  SplitCsv out;
  std::istringstream in(text);
  std::string line;
  const auto fields = [](const std::string& l) {
    std::vector<std::string> f;
    std::istringstream s(l);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    return f;
  };
  if (std::getline(in, line)) out.header = fields(line);
  while (std::getline(in, line)) out.rows.push_back(fields(line));
  return out;
}
/// Every field of the rows as a number (std::stod).
inline std::vector<std::vector<double>> numbers(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::vector<double>> out;
  for (const auto& r : rows) {
    std::vector<double> v;
    for (const std::string& f : r) v.push_back(std::stod(f));
    out.push_back(std::move(v));
  }
  return out;
}

/// A .mat file open for reading; its variables freed with it.
class MatReader {
 public:
  explicit MatReader(const std::filesystem::path& path) : mat_(Mat_Open(path.c_str(), MAT_ACC_RDONLY)) {}
  ~MatReader() {
    for (matvar_t* v : read_) Mat_VarFree(v);
    if (mat_) Mat_Close(mat_);
  }
  MatReader(const MatReader&) = delete;
  MatReader& operator=(const MatReader&) = delete;
  [[nodiscard]] bool open() const noexcept { return mat_ != nullptr; }
  /// The variable, or nullptr.
  matvar_t* operator[](const char* name) {
    matvar_t* v = mat_ ? Mat_VarRead(mat_, name) : nullptr;
    if (v) read_.push_back(v);
    return v;
  }
  /// A real variable's values, column-major.
  std::vector<double> values(const char* name) {
    const matvar_t* v = (*this)[name];
    if (!v || v->class_type != MAT_C_DOUBLE || v->isComplex) return {};
    const auto* d = static_cast<const double*>(v->data);
    return {d, d + v->dims[0] * v->dims[1]};
  }
  /// A char matrix variable's rows, their padding trimmed.
  std::vector<std::string> texts(const char* name) { return rows_of((*this)[name]); }

 private:
  mat_t* mat_;
  std::vector<matvar_t*> read_;
};

/// A struct's scalar double field, or NaN.
inline double field_number(const matvar_t* s, const char* field) {
  const matvar_t* f = s ? Mat_VarGetStructFieldByName(const_cast<matvar_t*>(s), field, 0) : nullptr;
  return f && f->class_type == MAT_C_DOUBLE && f->dims[0] * f->dims[1] == 1 ? *static_cast<const double*>(f->data)
                                                                              : std::nan("");
}

/// A struct's double field's values (column-major), or none.
inline std::vector<double> field_values(const matvar_t* s, const char* field) {
  const matvar_t* f = s ? Mat_VarGetStructFieldByName(const_cast<matvar_t*>(s), field, 0) : nullptr;
  if (!f || f->class_type != MAT_C_DOUBLE || f->isComplex) return {};
  const auto* d = static_cast<const double*>(f->data);
  return {d, d + f->dims[0] * f->dims[1]};
}

}  // namespace shakearray::testing
