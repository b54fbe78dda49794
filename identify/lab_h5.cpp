// HDF5 lab records (lab_data.hpp): each channel a one-dimensional numeric dataset named by
// its path ("/daq/acc" or "acc"), its unit from a string attribute "units" or "unit", the
// time a dataset too or, where there is none, an attribute "dt" (s) or "sample_rate_hz"
// (Hz) on the channel's dataset or the file's root.
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "lab_columns.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray::identify::detail {
namespace {

// One HDF5 identifier, closed at scope end by its own close function.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool ok() const noexcept { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

std::string dataset_path(const std::string& column) { return column.empty() || column[0] == '/' ? column : "/" + column; }

// Whether every group along the path and the object exist (H5Lexists step by step, as it
// asks).
bool exists(hid_t file, const std::string& path) {
  std::size_t at = 1;
  while (at <= path.size()) {
    const std::size_t next = path.find('/', at);
    const std::string part = path.substr(0, next);
    if (part.size() > 1 && H5Lexists(file, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) break;
    at = next + 1;
  }
  return H5Oexists_by_name(file, path.c_str(), H5P_DEFAULT) > 0;
}

// A string attribute of an object (fixed or variable length), if it has one.
std::optional<std::string> string_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return std::nullopt;
  Handle a(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return std::nullopt;
  Handle type(H5Aget_type(a.get()), H5Tclose);
  if (!type.ok() || H5Tget_class(type.get()) != H5T_STRING) return std::nullopt;
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return std::nullopt;
  if (H5Tis_variable_str(type.get()) > 0) {
    char* text = nullptr;
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    if (H5Aread(a.get(), mem.get(), &text) < 0 || !text) return std::nullopt;
    std::string s(text);
    H5free_memory(text);
    return s;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > 4096) return std::nullopt;
  std::string s(size, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), size);
  if (H5Aread(a.get(), mem.get(), s.data()) < 0) return std::nullopt;
  s.resize(std::char_traits<char>::length(s.c_str()));
  return trim(s);
}

// A scalar numeric attribute, if there is one.
std::optional<double> number_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return std::nullopt;
  Handle a(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) return std::nullopt;
  Handle type(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t k = H5Tget_class(type.get());
  if (k != H5T_FLOAT && k != H5T_INTEGER) return std::nullopt;
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return std::nullopt;
  double v = 0.0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0 || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<double> interval_attribute(hid_t object) {
  for (const char* name : {"dt", "dt_s", "sampling_interval", "sample_interval"})
    if (auto v = number_attribute(object, name); v && *v > 0.0) return *v;
  for (const char* name : {"sample_rate_hz", "sample_rate", "sampling_rate", "fs", "fs_hz"})
    if (auto v = number_attribute(object, name); v && *v > 0.0) return 1.0 / *v;
  return std::nullopt;
}

}  // namespace

Columns read_h5(const LabDataSpec& spec, const std::vector<std::string>& wanted, const std::string& file) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are ours to report, in one line
  if (H5Fis_hdf5(spec.file.c_str()) <= 0) throw LabDataError(file + ": not an HDF5 file");
  Handle f(H5Fopen(spec.file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) throw LabDataError(file + ": the HDF5 file does not open (damaged?)");
  Columns c;
  if (auto dt = interval_attribute(f.get())) {
    c.header_dt_s = *dt;
    c.header_dt_key = "root attribute";
  }
  for (const std::string& column : wanted) {
    if (std::find(c.names.begin(), c.names.end(), column) != c.names.end()) continue;
    const std::string path = dataset_path(column);
    if (path.size() < 2 || !exists(f.get(), path)) {
      if (column == "time" && spec.time_column == "time") continue;  // the default, absent: timed otherwise
      throw LabDataError(file + ": no dataset '" + check::printable(path) + "'");
    }
    Handle d(H5Dopen2(f.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) throw LabDataError(file + ": '" + check::printable(path) + "' is not a dataset");
    Handle type(H5Dget_type(d.get()), H5Tclose);
    const H5T_class_t k = H5Tget_class(type.get());
    if (k != H5T_FLOAT && k != H5T_INTEGER)
      throw LabDataError(file + ": dataset '" + check::printable(path) + "' is not numbers (HDF5 class " + std::to_string(k) + ")");
    Handle space(H5Dget_space(d.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 1 || rank > 2) throw LabDataError(file + ": dataset '" + check::printable(path) + "' is not a vector");
    hsize_t dims[2] = {1, 1};
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    if (rank == 2 && dims[0] != 1 && dims[1] != 1)
      throw LabDataError(file + ": dataset '" + check::printable(path) + "' is a " + std::to_string(dims[0]) + " x " +
                         std::to_string(dims[1]) + " matrix; a channel is a vector");
    const std::uint64_t n = static_cast<std::uint64_t>(dims[0]) * dims[1];
    if (n > kMaxMatValues)
      throw LabDataError(file + ": dataset '" + check::printable(path) + "' claims " + std::to_string(n) + " values, beyond the " +
                         std::to_string(kMaxMatValues) + " a record may hold");
    std::vector<double> values(n);
    if (n > 0 && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
      throw LabDataError(file + ": dataset '" + check::printable(path) + "' does not read (damaged?)");
    std::string unit;
    for (const char* name : {"units", "unit", "Units", "UNITS", "Unit"})
      if (auto u = string_attribute(d.get(), name)) {
        unit = *u;
        break;
      }
    if (!(c.header_dt_s > 0.0))
      if (auto dt = interval_attribute(d.get())) {
        c.header_dt_s = *dt;
        c.header_dt_key = "attribute of " + path;
      }
    c.names.push_back(column);
    c.units.push_back(unit);
    c.values.push_back(std::move(values));
    c.text.push_back(false);
  }
  return c;
}

}  // namespace shakearray::identify::detail
