#include "shakearray/experiments/output/mat_file.hpp"

#include "shakearray/identify/lab_data.hpp"

#include <matio.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace shakearray {

namespace {

matvar_t* as_var(void* v) { return static_cast<matvar_t*>(v); }

// A variable that owns a copy of its data (libmatio frees it with the variable).
matvar_t* real_matrix(const char* name, std::size_t rows, std::size_t cols, const double* values) {
  std::size_t dims[2] = {rows, cols};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(values), 0);
}

// UTF-16 code units of UTF-8 text (v7.3 stores char as UTF-16); a malformed byte is kept as
// its own code unit.
std::vector<std::uint16_t> utf16(const std::string& s) {
  std::vector<std::uint16_t> out;
  for (std::size_t k = 0; k < s.size();) {
    const auto b = static_cast<unsigned char>(s[k]);
    const int extra = b >= 0xF0 ? 3 : b >= 0xE0 ? 2 : b >= 0xC0 ? 1 : 0;
    char32_t c = extra == 0 ? b : b & (0x3F >> extra);
    bool ok = k + static_cast<std::size_t>(extra) < s.size();
    for (int i = 1; ok && i <= extra; ++i) {
      const auto n = static_cast<unsigned char>(s[k + static_cast<std::size_t>(i)]);
      ok = (n & 0xC0) == 0x80;
      c = (c << 6) | (n & 0x3F);
    }
    if (!ok) {
      out.push_back(b);
      ++k;
      continue;
    }
    if (c >= 0x10000) {
      c -= 0x10000;
      out.push_back(static_cast<std::uint16_t>(0xD800 + (c >> 10)));
      out.push_back(static_cast<std::uint16_t>(0xDC00 + (c & 0x3FF)));
    } else {
      out.push_back(static_cast<std::uint16_t>(c));
    }
    k += static_cast<std::size_t>(extra) + 1;
  }
  return out;
}

// A rows x L char matrix, one text a row, padded with spaces (what MATLAB's char({...})
// gives); 0 x 0 for no texts.
matvar_t* char_matrix(const char* name, const std::vector<std::string>& values) {
  std::vector<std::vector<std::uint16_t>> rows;
  std::size_t width = 0;
  for (const std::string& v : values) {
    rows.push_back(utf16(v));
    width = std::max(width, rows.back().size());
  }
  std::vector<std::uint16_t> data(rows.size() * width, u' ');
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c) data[c * rows.size() + r] = rows[r][c];
  std::size_t dims[2] = {width == 0 ? 0 : rows.size(), width};
  return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims, data.data(), 0);
}

matvar_t* char_row(const char* name, const std::string& s) {
  matvar_t* v = char_matrix(name, {s});
  if (v && s.empty()) v->dims[0] = 1;  // '' is 1 x 0 in MATLAB
  return v;
}

}  // namespace

std::string matlab_name(const std::string& key) {
  std::string out;
  for (const char c : key) out += std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '_';
  if (out.empty() || !std::isalpha(static_cast<unsigned char>(out[0]))) out = "x" + out;
  if (out.size() > 63) out.resize(63);
  return out;
}

std::string unit_of_column(const std::string& name) {
  static const std::pair<const char*, const char*> suffixes[] = {
      {"_m_s2", "m/s^2"}, {"_m_s", "m/s"}, {"_m", "m"},   {"_s", "s"},     {"_hz", "Hz"}, {"_pa", "Pa"},
      {"_n", "N"},        {"_ms", "ms"},   {"_db", "dB"}, {"_deg", "deg"}, {"_pct", "%"}, {"_kg", "kg"}};
  for (const auto& [suffix, unit] : suffixes) {
    const std::string s = suffix;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) return unit;
  }
  return "";
}

MatFile::MatFile(const std::filesystem::path& path) : path_(path) {
  identify::quiet_hdf5();
  mat_ = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT73);
  if (!mat_) throw std::runtime_error("cannot create the MATLAB file '" + path.string() + "'");
}

MatFile::~MatFile() {
  if (mat_) Mat_Close(static_cast<mat_t*>(mat_));
}

void MatFile::write_var(void* var, const std::string& name) {
  if (!var) throw std::runtime_error("'" + path_.string() + "': cannot make the variable '" + name + "'");
  const int rc = Mat_VarWrite(static_cast<mat_t*>(mat_), as_var(var), MAT_COMPRESSION_NONE);
  Mat_VarFree(as_var(var));
  if (rc != 0) throw std::runtime_error("'" + path_.string() + "': cannot write the variable '" + name + "'");
}

void MatFile::matrix(const std::string& name, std::size_t rows, std::size_t cols, std::span<const double> values) {
  if (values.size() != rows * cols) throw std::logic_error("MatFile::matrix: " + name + " of the wrong size");
  write_var(real_matrix(name.c_str(), rows, cols, values.data()), name);
}

void MatFile::complex_matrix(const std::string& name, std::size_t rows, std::size_t cols,
                             std::span<const std::complex<double>> values) {
  if (values.size() != rows * cols) throw std::logic_error("MatFile::complex_matrix: " + name + " of the wrong size");
  std::vector<double> re(values.size()), im(values.size());
  for (std::size_t k = 0; k < values.size(); ++k) re[k] = values[k].real(), im[k] = values[k].imag();
  mat_complex_split_t split{re.data(), im.data()};
  std::size_t dims[2] = {rows, cols};
  write_var(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &split, MAT_F_COMPLEX), name);
}

void MatFile::texts(const std::string& name, const std::vector<std::string>& values) {
  write_var(char_matrix(name.c_str(), values), name);
}

void MatFile::text(const std::string& name, const std::string& value) { write_var(char_row(name.c_str(), value), name); }

namespace {
using Renamed = std::vector<std::pair<std::string, std::string>>;
matvar_t* json_var(const char* name, const nlohmann::json& v, Renamed& renamed);

// The MATLAB field names of an object's keys, the renamed ones noted; two keys that map
// to one name: the later gets a number.
std::vector<std::string> field_names(const nlohmann::json& object, Renamed& renamed) {
  std::vector<std::string> fields;
  for (auto it = object.begin(); it != object.end(); ++it) {
    std::string f = matlab_name(it.key());
    for (int k = 2; std::find(fields.begin(), fields.end(), f) != fields.end(); ++k)
      f = matlab_name(it.key()).substr(0, 60) + "_" + std::to_string(k);
    if (f != it.key() && std::find(renamed.begin(), renamed.end(), std::pair{it.key(), f}) == renamed.end())
      renamed.emplace_back(it.key(), f);
    fields.push_back(f);
  }
  return fields;
}

matvar_t* make_struct(const char* name, const std::vector<std::string>& fields) {
  std::vector<const char*> names;
  for (const std::string& f : fields) names.push_back(f.c_str());
  std::size_t dims[2] = {1, 1};
  return Mat_VarCreateStruct(name, 2, dims, names.empty() ? nullptr : names.data(), static_cast<unsigned>(names.size()));
}

matvar_t* logical_matrix(const char* name, std::size_t rows, std::size_t cols, const std::vector<std::uint8_t>& b) {
  std::size_t dims[2] = {rows, cols};
  return Mat_VarCreate(name, MAT_C_UINT8, MAT_T_UINT8, 2, dims, const_cast<std::uint8_t*>(b.data()), MAT_F_LOGICAL);
}

template <class Pred>
bool all_of(const nlohmann::json& a, Pred p) {
  return std::all_of(a.begin(), a.end(), p);
}

// A JSON array: `column` lays one element a row (a field of a struct of columns), otherwise
// numbers and logicals are a row vector (a top-level array).
matvar_t* array_var(const char* name, const nlohmann::json& a, Renamed& renamed, bool column) {
  const std::size_t n = a.size();
  const auto shape = [&](std::size_t k, std::size_t& rows, std::size_t& cols) {
    rows = column ? k : 1;
    cols = column ? 1 : k;
  };
  std::size_t rows = 0, cols = 0;
  if (n == 0) return real_matrix(name, 0, 0, nullptr);
  // numbers, null among them NaN
  if (all_of(a, [](const auto& e) { return e.is_number() || e.is_null(); })) {
    std::vector<double> x;
    for (const auto& e : a) x.push_back(e.is_null() ? std::numeric_limits<double>::quiet_NaN() : e.template get<double>());
    shape(n, rows, cols);
    return real_matrix(name, rows, cols, x.data());
  }
  if (all_of(a, [](const auto& e) { return e.is_boolean(); })) {
    std::vector<std::uint8_t> b;
    for (const auto& e : a) b.push_back(e.template get<bool>() ? 1 : 0);
    shape(n, rows, cols);
    return logical_matrix(name, rows, cols, b);
  }
  // strings, null among them blank
  if (all_of(a, [](const auto& e) { return e.is_string() || e.is_null(); })) {
    std::vector<std::string> t;
    for (const auto& e : a) t.push_back(e.is_null() ? std::string() : e.template get<std::string>());
    return char_matrix(name, t);
  }
  // rows of numbers of one length: a matrix, one element a row
  const std::size_t width = a[0].is_array() ? a[0].size() : 0;
  if (width > 0 && all_of(a, [&](const auto& e) {
        return e.is_array() && e.size() == width && all_of(e, [](const auto& x) { return x.is_number(); });
      })) {
    std::vector<double> x(n * width);
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t c = 0; c < width; ++c) x[c * n + r] = a[r][c].template get<double>();
    return real_matrix(name, n, width, x.data());
  }
  // objects: a struct of columns (table2struct(T, 'ToScalar', true)), a field for each key
  // of any of them (in nlohmann::json's order, sorted), null where an element lacks it
  if (all_of(a, [](const auto& e) { return e.is_object(); })) {
    nlohmann::json keys = nlohmann::json::object();  // their union
    for (const auto& e : a)
      for (auto it = e.begin(); it != e.end(); ++it) keys[it.key()] = nullptr;
    const std::vector<std::string> fields = field_names(keys, renamed);
    matvar_t* s = make_struct(name, fields);
    std::size_t k = 0;
    for (auto key = keys.begin(); key != keys.end(); ++key, ++k) {
      nlohmann::json col = nlohmann::json::array();
      for (const auto& e : a) col.push_back(e.contains(key.key()) ? e.at(key.key()) : nlohmann::json());
      Mat_VarSetStructFieldByName(s, fields[k].c_str(), 0, array_var(nullptr, col, renamed, true));
    }
    return s;
  }
  // anything else: a struct of its elements, item1 ... itemN
  std::vector<std::string> fields;
  for (std::size_t k = 0; k < n; ++k) fields.push_back("item" + std::to_string(k + 1));
  matvar_t* s = make_struct(name, fields);
  for (std::size_t k = 0; k < n; ++k) Mat_VarSetStructFieldByName(s, fields[k].c_str(), 0, json_var(nullptr, a[k], renamed));
  return s;
}

matvar_t* json_var(const char* name, const nlohmann::json& v, Renamed& renamed) {
  if (v.is_object()) {
    const std::vector<std::string> fields = field_names(v, renamed);
    matvar_t* s = make_struct(name, fields);
    std::size_t k = 0;
    for (auto it = v.begin(); it != v.end(); ++it, ++k)
      Mat_VarSetStructFieldByName(s, fields[k].c_str(), 0, json_var(nullptr, *it, renamed));
    return s;
  }
  if (v.is_array()) return array_var(name, v, renamed, false);
  if (v.is_string()) return char_row(name, v.get<std::string>());
  if (v.is_boolean()) return logical_matrix(name, 1, 1, {static_cast<std::uint8_t>(v.get<bool>() ? 1 : 0)});
  if (v.is_number()) {
    const double x = v.get<double>();
    return real_matrix(name, 1, 1, &x);
  }
  return real_matrix(name, 0, 0, nullptr);  // null
}
}  // namespace

void MatFile::json(const std::string& name, const nlohmann::json& value) {
  write_var(json_var(name.c_str(), value, renamed_), name);
}

void MatFile::append_rows(const std::string& name, std::size_t width, std::span<const double> rows) {
  if (width == 0 || rows.size() % width != 0) throw std::logic_error("MatFile::append_rows: rows of another width");
  const std::size_t n = rows.size() / width;
  if (n == 0) return;
  scratch_.resize(rows.size());
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < width; ++c) scratch_[c * n + r] = rows[r * width + c];
  std::size_t dims[2] = {n, width};
  matvar_t* v = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, scratch_.data(), MAT_F_DONT_COPY_DATA);
  if (!v) throw std::runtime_error("'" + path_.string() + "': cannot make the variable '" + name + "'");
  const int rc = Mat_VarWriteAppend(static_cast<mat_t*>(mat_), v, MAT_COMPRESSION_NONE, 1);
  Mat_VarFree(v);
  if (rc != 0) throw std::runtime_error("'" + path_.string() + "': cannot append to the variable '" + name + "'");
}

void MatFile::close() {
  if (!mat_) return;
  if (!renamed_.empty()) {
    // a struct of two char matrices, row k of each one renaming
    std::vector<std::string> keys, fields;
    for (const auto& [key, field] : renamed_) keys.push_back(key), fields.push_back(field);
    matvar_t* s = make_struct("renamed", {"key", "field"});
    Mat_VarSetStructFieldByName(s, "key", 0, char_matrix(nullptr, keys));
    Mat_VarSetStructFieldByName(s, "field", 0, char_matrix(nullptr, fields));
    write_var(s, "renamed");
    renamed_.clear();
  }
  const int rc = Mat_Close(static_cast<mat_t*>(mat_));
  mat_ = nullptr;
  if (rc != 0) throw std::runtime_error("cannot close the MATLAB file '" + path_.string() + "'");
}

void MatHistorySink::begin(const std::vector<std::string>& channels, double fs_hz, int, std::size_t) {
  names_ = {"t_s"};
  names_.insert(names_.end(), channels.begin(), channels.end());
  width_ = channels.size();
  fs_ = fs_hz;
  row_ = 0;
  pending_.clear();
}

void MatHistorySink::write(const double* rows, std::size_t n_rows) {
  for (std::size_t k = 0; k < n_rows; ++k, ++row_) {
    if (row_ % decimation_ != 0) continue;
    pending_.push_back(static_cast<double>(row_) / fs_);
    pending_.insert(pending_.end(), rows + k * width_, rows + (k + 1) * width_);
  }
  if (pending_.size() >= (std::size_t{1} << 20)) flush();  // 8 MB a write
}

void MatHistorySink::flush() {
  if (pending_.empty()) return;
  file_.append_rows("data", width_ + 1, pending_);
  written_ = true;
  pending_.clear();
}

void MatHistorySink::end() {
  flush();
  if (!written_) file_.matrix("data", 0, width_ + 1, {});  // a run stopped before its first row
  file_.texts("channels", names_);
  std::vector<std::string> units;
  for (const std::string& n : names_) units.push_back(unit_of_column(n));
  file_.texts("units", units);
}

void write_frequency_response(MatFile& file, const std::vector<double>& f_hz, const std::vector<std::string>& names,
                              const std::vector<std::vector<std::complex<double>>>& columns) {
  file.matrix("f_hz", f_hz.size(), 1, f_hz);
  std::vector<std::complex<double>> H;
  for (const auto& c : columns) {
    if (c.size() != f_hz.size()) throw std::logic_error("write_frequency_response: a column of another length");
    H.insert(H.end(), c.begin(), c.end());
  }
  file.complex_matrix("H", f_hz.size(), columns.size(), H);
  file.texts("channels", names);
}

void write_state_space(MatFile& file, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                       const Eigen::MatrixXd& D, const std::vector<std::pair<std::string, std::string>>& states,
                       const std::vector<std::pair<std::string, std::string>>& inputs,
                       const std::vector<std::pair<std::string, std::string>>& outputs) {
  const auto put = [&](const char* name, const Eigen::MatrixXd& m) {
    file.matrix(name, static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols()),
                std::span<const double>(m.data(), static_cast<std::size_t>(m.size())));
  };
  put("A", A);
  put("B", B);
  put("C", C);
  put("D", D);
  const auto names = [&](const char* name, const char* unit_name, const std::vector<std::pair<std::string, std::string>>& s) {
    std::vector<std::string> n, u;
    for (const auto& [a, b] : s) n.push_back(a), u.push_back(b);
    file.texts(name, n);
    file.texts(unit_name, u);
  };
  names("states", "state_units", states);
  names("inputs", "input_units", inputs);
  names("outputs", "output_units", outputs);
}

void write_table(MatFile& file, const std::vector<std::string>& names, const std::vector<std::vector<double>>& columns) {
  if (names.size() != columns.size()) throw std::logic_error("write_table: names and columns differ in number");
  const std::size_t rows = columns.empty() ? 0 : columns[0].size();
  std::vector<double> data;
  for (const auto& c : columns) {
    if (c.size() != rows) throw std::logic_error("write_table: columns of different lengths");
    data.insert(data.end(), c.begin(), c.end());
  }
  file.matrix("data", rows, columns.size(), data);
  file.texts("channels", names);
  std::vector<std::string> units;
  for (const std::string& n : names) units.push_back(unit_of_column(n));
  file.texts("units", units);
}

void write_suite_results(MatFile& file, const std::vector<std::string>& header,
                         const std::vector<std::vector<std::string>>& rows) {
  std::vector<const char*> fields;
  std::vector<std::string> names;
  for (const std::string& h : header) names.push_back(matlab_name(h));
  for (const std::string& n : names) fields.push_back(n.c_str());
  std::size_t dims[2] = {1, 1};
  matvar_t* s = Mat_VarCreateStruct("results", 2, dims, fields.data(), static_cast<unsigned>(fields.size()));
  for (std::size_t c = 0; c < header.size(); ++c) {
    bool numbers = true;
    std::vector<double> x;
    for (const auto& r : rows) {
      const std::string& t = c < r.size() ? r[c] : std::string();
      if (t.empty()) {
        x.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      double v = 0.0;
      const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
      if (res.ec != std::errc() || res.ptr != t.data() + t.size()) {
        numbers = false;
        break;
      }
      x.push_back(v);
    }
    matvar_t* field = nullptr;
    if (numbers) {
      field = real_matrix(nullptr, rows.size(), 1, x.data());
    } else {
      std::vector<std::string> texts;
      for (const auto& r : rows) texts.push_back(c < r.size() ? r[c] : std::string());
      field = char_matrix(nullptr, texts);
    }
    Mat_VarSetStructFieldByName(s, names[c].c_str(), 0, field);
  }
  file.write_var(s, "results");
}

}  // namespace shakearray
