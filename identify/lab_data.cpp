#include "shakearray/identify/lab_data.hpp"

#include "lab_columns.hpp"

#include <dlfcn.h>
#include <matio.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "shakearray/core/record.hpp"
#include "shakearray/core/resources.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray::identify {
// HDF5 (libmatio's v7.3 backend) prints its error stack to stderr on every failure: a
// truncated v7.3 file gave 14 lines of diagnostics before our one-line error. Its automatic
// printing is turned off for the calling thread, through the library libmatio has loaded
// (looked up at run time: ShakeArray does not link HDF5 itself); where it is not loaded,
// nothing is done.
void quiet_hdf5() noexcept {
  using SetAuto = int (*)(std::int64_t, void*, void*);  // H5Eset_auto2(hid_t, H5E_auto2_t, void*)
  static const auto set_auto = reinterpret_cast<SetAuto>(::dlsym(RTLD_DEFAULT, "H5Eset_auto2"));
  if (set_auto) (void)set_auto(0 /* H5E_DEFAULT */, nullptr, nullptr);
}

namespace {

using detail::Columns;
using detail::fmt;
using detail::lower;
using detail::sample_at;
using detail::trim;

// ---- .mat through libmatio -------------------------------------------------------------

struct MatFile {
  mat_t* mat = nullptr;
  ~MatFile() {
    if (mat) Mat_Close(mat);
  }
};
struct MatVar {
  matvar_t* v = nullptr;
  ~MatVar() {
    if (v) Mat_VarFree(v);
  }
};

std::vector<double> numeric_vector(matvar_t* v, const std::string& what) {
  if (!v) throw LabDataError(what + " is missing");
  if (v->isComplex) throw LabDataError(what + " is complex, not real numbers");
  std::size_t n = 1;
  int non_singleton = 0;
  for (int k = 0; k < v->rank; ++k) {
    n *= v->dims[k];
    if (v->dims[k] > 1) ++non_singleton;
  }
  if (non_singleton > 1) throw LabDataError(what + " is a matrix; a channel is a vector");
  if (!v->data && n > 0) throw LabDataError(what + " holds no data");
  // The dimensions must agree with the bytes read (a damaged file may claim more).
  if (v->data_size <= 0 || n > v->nbytes / static_cast<std::size_t>(v->data_size))
    throw LabDataError(what + " is damaged: its dimensions claim more values than it holds");
  std::vector<double> out(n);
  auto copy = [&](auto* p) {
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(p[i]);
  };
  switch (v->data_type) {
    case MAT_T_DOUBLE: copy(static_cast<const double*>(v->data)); break;
    case MAT_T_SINGLE: copy(static_cast<const float*>(v->data)); break;
    case MAT_T_INT8: copy(static_cast<const std::int8_t*>(v->data)); break;
    case MAT_T_UINT8: copy(static_cast<const std::uint8_t*>(v->data)); break;
    case MAT_T_INT16: copy(static_cast<const std::int16_t*>(v->data)); break;
    case MAT_T_UINT16: copy(static_cast<const std::uint16_t*>(v->data)); break;
    case MAT_T_INT32: copy(static_cast<const std::int32_t*>(v->data)); break;
    case MAT_T_UINT32: copy(static_cast<const std::uint32_t*>(v->data)); break;
    case MAT_T_INT64: copy(static_cast<const std::int64_t*>(v->data)); break;
    case MAT_T_UINT64: copy(static_cast<const std::uint64_t*>(v->data)); break;
    default: throw LabDataError(what + " is not numeric (class " + std::to_string(static_cast<int>(v->class_type)) + ")");
  }
  return out;
}

// Elements of a variable, from its dimensions.
std::size_t elements_of(const matvar_t* v) {
  std::size_t n = 1;
  for (int k = 0; k < v->rank; ++k) n *= v->dims[k];
  return n;
}

// A struct (array) whose field table is all there: libmatio's field getters index it by
// the dimensions without checking, so a damaged file must be caught first.
bool struct_whole(const matvar_t* v) {
  if (!v || v->class_type != MAT_C_STRUCT || !v->data) return false;
  const std::size_t cells = elements_of(v) * Mat_VarGetNumberOfFields(const_cast<matvar_t*>(v));
  return cells > 0 && v->nbytes / sizeof(matvar_t*) >= cells;
}

// The field of element `index`, or null if the struct is damaged or has no such field.
// Looked up here, not by Mat_VarGetStructFieldByName, which trusts a damaged file's field
// table (a fuzzed file crashed it).
matvar_t* field(matvar_t* v, const char* name, std::size_t index) {
  if (!struct_whole(v) || index >= elements_of(v)) return nullptr;
  const unsigned nfields = Mat_VarGetNumberOfFields(v);
  char* const* names = Mat_VarGetStructFieldnames(v);
  if (!names) return nullptr;
  for (unsigned k = 0; k < nfields; ++k)
    if (names[k] && std::string_view(names[k]) == name)
      return static_cast<matvar_t**>(v->data)[index * nfields + k];
  return nullptr;
}

std::string mat_string(matvar_t* v) {
  if (!v || v->class_type != MAT_C_CHAR || !v->data) return {};
  std::size_t n = elements_of(v);
  if (v->data_size <= 0) return {};
  n = std::min(n, v->nbytes / static_cast<std::size_t>(v->data_size));  // never past what was read
  std::string s;
  if (v->data_size == 1) {
    s.assign(static_cast<const char*>(v->data), n);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto c = v->data_size == 2 ? static_cast<const std::uint16_t*>(v->data)[i] : static_cast<const std::uint32_t*>(v->data)[i];
      s.push_back(c < 128 ? static_cast<char>(c) : '?');
    }
  }
  return s;
}

// ---- .mat v5 layout, checked before libmatio reads a value -------------------------------
//
// libmatio allocates what a variable's dimensions claim and reads that many values, from
// the next variable's bytes or beyond the file if the variable holds fewer. So an
// uncompressed v5 file's elements are walked first (tags only, the data skipped): every
// element within its parent and the file, and every numeric or char array's data at least
// as long as its dimensions claim, in structs and cells too. A compressed element is held
// to the file's extent here; its dimensions, like a v7.3 file's, are held to the budget
// (kMaxMatValues) from libmatio's header read, before the data are read.

class V5Walk {
 public:
  V5Walk(const std::filesystem::path& path, const std::string& file) : in_(path, std::ios::binary), file_(file) {
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(std::max<std::streamoff>(0, in_.tellg()));
  }
  /// False if the file is not a v5 .mat (v4, v7.3: not walked here).
  bool header() {
    unsigned char h[128];
    if (size_ < 128 || !read_at(0, h, 128)) return false;
    if (std::string_view(reinterpret_cast<const char*>(h), 10) == "MATLAB 7.3") return false;
    if (h[126] == 'I' && h[127] == 'M')
      swap_ = false;
    else if (h[126] == 'M' && h[127] == 'I')
      swap_ = true;
    else
      return false;
    return true;
  }
  void walk() {
    std::uint64_t at = 128;
    while (at + 8 <= size_) {
      const Tag t = tag(at, size_);
      if (t.type == kMiMatrix) matrix(t.data, t.data + t.bytes, "variable " + std::to_string(++count_));
      at = t.next;
    }
  }

 private:
  static constexpr std::uint32_t kMiInt8 = 1, kMiInt32 = 5, kMiMatrix = 14;
  struct Tag {
    std::uint32_t type = 0;
    std::uint64_t bytes = 0, data = 0, next = 0;
  };
  bool read_at(std::uint64_t at, void* out, std::size_t n) {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(at));
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    return static_cast<std::size_t>(in_.gcount()) == n;
  }
  std::uint32_t u32(const unsigned char* p) const {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[swap_ ? 3 - i : i]) << (8 * i);
    return v;
  }
  [[noreturn]] void damaged(const std::string& what) const {
    throw LabDataError(file_ + ": the .mat file is damaged: " + what);
  }
  // The element at `at`, which must end by `end`.
  Tag tag(std::uint64_t at, std::uint64_t end) {
    unsigned char b[8];
    if (at + 8 > end || !read_at(at, b, 8)) damaged("an element's tag at byte " + std::to_string(at) + " is cut");
    Tag t;
    const std::uint32_t w = u32(b);
    if (w >> 16) {  // the small element format: the data in the tag's last 4 bytes
      t.type = w & 0xffff;
      t.bytes = w >> 16;
      if (t.bytes > 4) damaged("a small element at byte " + std::to_string(at) + " claims " + std::to_string(t.bytes) + " bytes");
      t.data = at + 4;
      t.next = at + 8;
      return t;
    }
    t.type = w;
    t.bytes = u32(b + 4);
    t.data = at + 8;
    t.next = t.data + (t.type == 15 ? t.bytes : (t.bytes + 7) / 8 * 8);  // compressed: not padded
    if (t.data + t.bytes > end)
      damaged("an element at byte " + std::to_string(at) + " claims " + std::to_string(t.bytes) + " bytes, past the end of " +
              (end == size_ ? "the file" : "its variable"));
    return t;
  }
  static std::uint64_t element_size(std::uint32_t type) {
    switch (type) {
      case 1: case 2: case 16: return 1;          // int8, uint8, utf8
      case 3: case 4: case 17: return 2;          // int16, uint16, utf16
      case 5: case 6: case 7: case 18: return 4;  // int32, uint32, single, utf32
      case 9: case 12: case 13: return 8;         // double, int64, uint64
      default: return 0;
    }
  }
  // An miMATRIX element's contents, [at, end).
  void matrix(std::uint64_t at, std::uint64_t end, const std::string& what) {
    if (at == end) return;  // an empty field or cell
    unsigned char b[8];
    const Tag flags = tag(at, end);
    if (flags.bytes < 8 || !read_at(flags.data, b, 8)) damaged(what + ": its array flags are cut");
    const std::uint32_t cls = u32(b) & 0xff;
    const bool complex = (u32(b) & 0x0800) != 0;
    const Tag dims = tag(flags.next, end);
    if (dims.type != kMiInt32 || dims.bytes < 8 || dims.bytes % 4) damaged(what + ": its dimensions are not int32");
    std::uint64_t n = 1;
    bool overflow = false;
    for (std::uint64_t k = 0; k < dims.bytes / 4; ++k) {
      if (!read_at(dims.data + 4 * k, b, 4)) damaged(what + ": its dimensions are cut");
      const auto d = static_cast<std::int32_t>(u32(b));
      if (d < 0) damaged(what + ": a negative dimension (" + std::to_string(d) + ")");
      if (d != 0 && n > std::numeric_limits<std::uint64_t>::max() / static_cast<std::uint64_t>(d)) overflow = true;
      n *= static_cast<std::uint64_t>(d);
    }
    const Tag name = tag(dims.next, end);
    std::string label = what;
    if (name.type == kMiInt8 && name.bytes > 0 && name.bytes <= 64) {
      std::string s(name.bytes, '\0');
      if (read_at(name.data, s.data(), s.size())) label = "variable '" + s + "'";
    }
    if (overflow) damaged(label + ": its dimensions overflow");
    std::uint64_t next = name.next;
    if ((cls >= 6 && cls <= 15) || cls == 4) {  // numeric, char
      for (int part = 0; part < (complex ? 2 : 1); ++part) {
        const Tag data = tag(next, end);
        const std::uint64_t size = element_size(data.type);
        if (size == 0) damaged(label + ": its data have an unknown type " + std::to_string(data.type));
        if (data.bytes / size < n)
          damaged(label + " claims " + std::to_string(n) + " values but holds " + std::to_string(data.bytes / size));
        next = data.next;
      }
    } else if (cls == 2) {  // struct: field name length, names, then every element's fields
      const Tag len = tag(next, end);
      if (len.bytes < 4 || !read_at(len.data, b, 4)) damaged(label + ": its field name length is cut");
      const std::uint32_t l = u32(b);
      const Tag names = tag(len.next, end);
      const std::uint64_t fields = l ? names.bytes / l : 0;
      next = names.next;
      if (fields && n > (end - next) / (8 * fields)) damaged(label + " claims " + std::to_string(n) + " elements of " + std::to_string(fields) + " fields, more than it holds");
      for (std::uint64_t k = 0; k < n * fields; ++k) {
        const Tag f = tag(next, end);
        if (f.type != kMiMatrix) damaged(label + ": a field is not an array");
        matrix(f.data, f.data + f.bytes, label + " field");
        next = f.next;
      }
    } else if (cls == 1) {  // cell
      if (n > (end - next) / 8) damaged(label + " claims " + std::to_string(n) + " cells, more than it holds");
      for (std::uint64_t k = 0; k < n; ++k) {
        const Tag f = tag(next, end);
        if (f.type != kMiMatrix) damaged(label + ": a cell is not an array");
        matrix(f.data, f.data + f.bytes, label + " cell");
        next = f.next;
      }
    }
  }
  std::ifstream in_;
  std::string file_;
  std::uint64_t size_ = 0;
  bool swap_ = false;
  int count_ = 0;
};

// Reads every variable the spec names from a .mat file into columns named by `column`.
Columns read_mat(const LabDataSpec& spec, std::vector<std::string> wanted, const std::string& file) {
  {
    V5Walk w(spec.file, file);
    if (w.header()) w.walk();
  }
  quiet_hdf5();
  MatFile f;
  f.mat = Mat_Open(spec.file.c_str(), MAT_ACC_RDONLY);
  if (!f.mat) throw LabDataError(file + ": not a MATLAB .mat file libmatio can open (v4, v5 or v7.3)");
  // The dSPACE layout: the first struct variable with fields X and Y.
  std::vector<std::string> plain;
  // First every variable's name and class (reading a variable in the middle of this walk
  // would move libmatio's position in the file), then the dSPACE struct if there is one.
  std::vector<std::pair<std::string, matio_classes>> infos;
  for (;;) {
    MatVar info;
    info.v = Mat_VarReadNextInfo(f.mat);
    if (!info.v) break;
    if (info.v->name) infos.emplace_back(info.v->name, info.v->class_type);
    // The budget, from the header alone (a compressed or v7.3 variable's dimensions).
    long double claimed = 1.0L;
    for (int k = 0; k < info.v->rank; ++k) claimed *= static_cast<long double>(info.v->dims[k]);
    if (claimed > static_cast<long double>(kMaxMatValues))
      throw LabDataError(file + ": variable '" + std::string(info.v->name ? info.v->name : "?") + "' claims " +
                         fmt(static_cast<double>(claimed)) + " values, beyond the " + fmt(static_cast<double>(kMaxMatValues)) +
                         " a record's variable may hold");
  }
  if (infos.empty())
    throw LabDataError(file + ": the .mat file holds no variable libmatio can read (it may be cut short or damaged)");
  MatVar dspace;
  for (const auto& [name, cls] : infos) {
    if (cls != MAT_C_STRUCT) {
      plain.push_back(name);
      continue;
    }
    if (dspace.v) continue;
    MatVar full;
    full.v = Mat_VarRead(f.mat, name.c_str());
    if (field(full.v, "X", 0) && field(full.v, "Y", 0)) {
      dspace.v = full.v;
      full.v = nullptr;
    }
  }
  Columns c;
  for (const std::string& name : wanted) {
    std::vector<double> data;
    bool got = false;
    if (std::find(plain.begin(), plain.end(), name) != plain.end()) {
      MatVar v;
      v.v = Mat_VarRead(f.mat, name.c_str());
      data = numeric_vector(v.v, file + ": variable '" + name + "'");
      got = true;
    } else if (dspace.v) {
      const std::string where = file + ": dSPACE struct '" + std::string(dspace.v->name) + "'";
      if (name == "X" || name == "time") {
        data = numeric_vector(field(field(dspace.v, "X", 0), "Data", 0), where + " X.Data");
        got = true;
      } else {
        matvar_t* y = field(dspace.v, "Y", 0);
        const std::size_t elems = struct_whole(y) ? elements_of(y) : 0;
        // Every element the name matches: two are ambiguous (a Name repeated under two
        // Paths), and the Path tells them apart.
        std::vector<std::size_t> matches;
        for (std::size_t i = 0; i < elems; ++i) {
          const std::string n = mat_string(field(y, "Name", i));
          const std::string p = mat_string(field(y, "Path", i));
          if (name == n || name == p || (!p.empty() && name == p + "/" + n)) matches.push_back(i);
        }
        if (matches.size() > 1) {
          std::string which;
          for (std::size_t i : matches) {
            const std::string p = mat_string(field(y, "Path", i));
            which += (which.empty() ? "" : ", ") + std::string("Y(") + std::to_string(i + 1) + ")" +
                     (p.empty() ? std::string() : " at '" + p + "'");
          }
          throw LabDataError(where + ": " + std::to_string(matches.size()) + " channels are named '" + name + "' (" + which +
                             "): give the column as Path/Name");
        }
        if (!matches.empty()) {
          const std::size_t i = matches.front();
          data = numeric_vector(field(y, "Data", i), where + " Y(" + std::to_string(i + 1) + ") '" +
                                                         mat_string(field(y, "Name", i)) + "'");
          got = true;
        }
      }
    }
    if (!got) {
      std::string have;
      for (const std::string& p : plain) have += (have.empty() ? "" : ", ") + p;
      if (dspace.v) {
        matvar_t* y = field(dspace.v, "Y", 0);
        const std::size_t elems = struct_whole(y) ? elements_of(y) : 0;
        for (std::size_t i = 0; i < elems; ++i) have += (have.empty() ? "" : ", ") + mat_string(field(y, "Name", i));
        have += (have.empty() ? "" : ", ") + std::string("X (dSPACE time)");
      }
      throw LabDataError(file + ": no variable or dSPACE channel '" + name + "' (there are: " + (have.empty() ? "none" : have) + ")");
    }
    c.names.push_back(name);
    c.units.emplace_back();
    c.values.push_back(std::move(data));
  }
  c.first_data_line = 0;
  return c;
}

// ---- checks -----------------------------------------------------------------------------

std::optional<std::size_t> find_column(const Columns& c, const std::string& column);

std::size_t column_index(const Columns& c, const std::string& column, const std::string& file, const std::string& what) {
  if (const std::optional<std::size_t> j = find_column(c, column)) return *j;
  std::size_t idx = 0;
  const auto [p, ec] = std::from_chars(column.data(), column.data() + column.size(), idx);
  if (ec == std::errc() && p == column.data() + column.size() && idx >= 1 && idx <= c.names.size()) return idx - 1;
  std::string have;
  for (const std::string& n : c.names) have += (have.empty() ? "" : ", ") + check::printable(n);
  throw LabDataError(file + ": " + what + ": no column '" + check::printable(column) + "' (the columns are: " + have + ")");
}

// The smallest step between distinct values of x: its quantum, where it was recorded to a
// fixed resolution.
double quantum(const std::vector<double>& x) {
  std::vector<double> v(x);
  std::sort(v.begin(), v.end());
  double q = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i] > v[i - 1]) q = std::min(q, v[i] - v[i - 1]);
  return std::isfinite(q) ? q : 0.0;
}

struct Clip {
  bool at_max = true;
  std::size_t first = 0, length = 0;
  double excess = 0.0;  // how far past the level the parabola of the run's neighbours goes
};

// A run of >= 2 samples held exactly at the extreme where the parabola fitted to up to 6
// samples on each side passes the level inside the run by more than 3 quanta, 0.1 % of
// the range and 4 times the parabola's own RMS misfit (the neighbours' noise).
std::optional<Clip> find_clipping(const std::vector<double>& x, double lo, double hi) {
  constexpr std::size_t kSide = 6;
  const std::size_t n = x.size();
  const double q = quantum(x);
  for (const bool at_max : {true, false}) {
    const double level = at_max ? hi : lo, sign = at_max ? 1.0 : -1.0;
    for (std::size_t i = 0; i < n;) {
      if (x[i] != level) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < n && x[j] == level) ++j;
      const std::size_t len = j - i;
      const std::size_t before = std::min(i, kSide), after = std::min(n - j, kSide);
      if (len >= 2 && before >= 2 && after >= 2) {
        // Least squares a + b t + c t^2, t in run lengths from the run's centre.
        const double centre = 0.5 * static_cast<double>(i + j - 1), unit = static_cast<double>(len);
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
        std::vector<std::pair<double, double>> pts;
        for (std::size_t k = i - before; k < i; ++k) pts.emplace_back((static_cast<double>(k) - centre) / unit, x[k]);
        for (std::size_t k = j; k < j + after; ++k) pts.emplace_back((static_cast<double>(k) - centre) / unit, x[k]);
        for (const auto& [t, v] : pts) {
          const Eigen::Vector3d phi(1.0, t, t * t);
          A += phi * phi.transpose();
          rhs += phi * (v - level);
        }
        const Eigen::Vector3d p = A.ldlt().solve(rhs);
        double ss = 0.0;
        for (const auto& [t, v] : pts) ss += std::pow(p(0) + p(1) * t + p(2) * t * t - (v - level), 2);
        const double misfit = std::sqrt(ss / static_cast<double>(pts.size()));
        double excess = 0.0;
        auto at = [&](double t) { excess = std::max(excess, sign * (p(0) + p(1) * t + p(2) * t * t)); };
        for (std::size_t k = i; k < j; ++k) at((static_cast<double>(k) - centre) / unit);
        if (p(2) != 0.0) {
          const double vertex = -p(1) / (2.0 * p(2));
          if (std::abs(vertex) <= 0.5) at(vertex);
        }
        if (std::isfinite(excess) && excess > 3.0 * q + 1e-3 * (hi - lo) + 4.0 * misfit)
          return Clip{at_max, i, len, excess};
      }
      i = j;
    }
  }
  return std::nullopt;
}

// `raw` is the column as the file has it (the message of a value beyond range quotes it);
// `range` the recorder's full scale in the raw unit (0: not stated).
void check_channel(const LabChannel& ch, const std::vector<double>& raw, double range, const Columns& c,
                   const std::string& file) {
  const std::vector<double>& x = ch.si;
  if (x.empty()) throw LabDataError(file + ": channel '" + ch.name + "' has no samples");
  double largest = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(raw[i]))
      throw LabDataError(file + ": channel '" + ch.name + "' is " + (std::isnan(raw[i]) ? "NaN" : "infinite") + " at " +
                         sample_at(i, c));
    if (!(std::abs(x[i]) <= kMaxSiMagnitude))
      throw LabDataError(file + ": channel '" + ch.name + "' is " + fmt(raw[i]) + " " + ch.unit + " (" + fmt(x[i]) + " " +
                         si_unit(ch.quantity) + ") at " + sample_at(i, c) + ", beyond the " + fmt(kMaxSiMagnitude) + " " +
                         si_unit(ch.quantity) + " a fit takes (check the value, the unit and the scale)");
    largest = std::max(largest, std::abs(x[i]));
  }
  if (largest < kMinSiMagnitude)
    throw LabDataError(file + ": channel '" + ch.name + "' is at most " + fmt(largest) + " " + si_unit(ch.quantity) +
                       ", below the " + fmt(kMinSiMagnitude) + " a fit takes (check the unit and the scale)");
  const auto [lo_it, hi_it] = std::minmax_element(x.begin(), x.end());
  const double lo = *lo_it, hi = *hi_it;
  if (lo == hi) throw LabDataError(file + ": channel '" + ch.name + "' is constant (" + fmt(lo) + "): nothing to fit");
  if (range > 0.0)
    for (std::size_t i = 0; i < raw.size(); ++i)
      if (std::abs(raw[i]) >= range)
        throw LabDataError(file + ": channel '" + ch.name + "' is clipped: " + fmt(raw[i]) + " " + ch.unit + " at " +
                           sample_at(i, c) + " is at the recorder's full scale of " + fmt(range) + " " + ch.unit);
  if (const std::optional<Clip> clip = find_clipping(x, lo, hi))
    throw LabDataError(file + ": channel '" + ch.name + "' is clipped: held at its " + (clip->at_max ? "maximum " : "minimum ") +
                       fmt(clip->at_max ? hi : lo) + " " + si_unit(ch.quantity) + " for " + std::to_string(clip->length) +
                       " samples from " + sample_at(clip->first, c) + ", where it was heading " + fmt(clip->excess) + " " +
                       si_unit(ch.quantity) + " past it");
}

bool is_text(const Columns& c, std::size_t j) { return j < c.text.size() && c.text[j]; }

// A column by its name (exact, then case-blind, then without its unit in brackets).
std::optional<std::size_t> find_column(const Columns& c, const std::string& column) {
  for (std::size_t j = 0; j < c.names.size(); ++j)
    if (c.names[j] == column) return j;
  const std::string want = lower(column);
  for (std::size_t j = 0; j < c.names.size(); ++j)
    if (lower(c.names[j]) == want) return j;
  for (std::size_t j = 0; j < c.names.size(); ++j)
    if (lower(detail::name_and_unit(c.names[j]).first) == want) return j;
  return std::nullopt;
}

bool is_sample_index(const std::string& name) {
  const std::string n = lower(detail::name_and_unit(name).first);
  return n == "sample" || n == "samples" || n == "sample number" || n == "sample no" || n == "sample no." ||
         n == "sample #" || n == "sample index" || n == "index" || n == "scan" || n == "scan number" || n == "point";
}

// A column counting samples, where the header gives the time: consecutive, or a sample is
// missing.
void check_sample_numbers(const Columns& c, const std::string& file) {
  for (std::size_t j = 0; j < c.names.size(); ++j) {
    if (is_text(c, j) || !is_sample_index(c.names[j])) continue;
    const std::vector<double>& v = c.values[j];
    for (std::size_t i = 1; i < v.size(); ++i)
      if (v[i] != v[i - 1] + 1.0)
        throw LabDataError(file + ": column '" + c.names[j] + "' goes from " + fmt(v[i - 1]) + " to " + fmt(v[i]) + " at " +
                           sample_at(i, c) + ": samples are missing or repeated, so the header's interval does not time them");
  }
}

LabRecord assemble(const LabDataSpec& spec, const Columns& c, const std::string& file, const std::string& format) {
  LabRecord r;
  r.file = file;
  r.format = format;
  std::size_t n = 0;
  for (std::size_t j = 0; j < c.values.size(); ++j)
    if (!is_text(c, j)) n = std::max(n, c.values[j].size());
  r.notes = c.notes;
  if (c.header_count && c.header_count != n)
    throw LabDataError(file + ": the header states " + std::to_string(c.header_count) + " samples, and the file holds " +
                       std::to_string(n) + (n < c.header_count ? " (is it cut short?)" : ""));
  // The time: the column named; else, for the default "time" that the file does not have,
  // a column of a usual time name, then the header's sampling interval; else an error.
  std::optional<std::size_t> tcol;
  bool from_header = false;
  if (!spec.time_column.empty()) {
    tcol = find_column(c, spec.time_column);
    if (!tcol && spec.time_column == "time")
      for (const char* name : {"t", "t_s", "time_s", "time (s)", "running time", "elapsed time", "x_value", "seconds"})
        if ((tcol = find_column(c, name))) break;
    if (!tcol && spec.time_column == "time" && c.header_dt_s > 0.0) from_header = true;
    if (!tcol && !from_header)
      (void)column_index(c, spec.time_column, file,
                         "the time (identify.time; set it to \"\" and give identify.sample_rate_hz for a record without one)");
  }
  if (tcol) {
    const std::size_t j = *tcol;
    if (is_text(c, j)) throw LabDataError(file + ": the time column '" + c.names[j] + "' holds text, not numbers");
    std::vector<double> t = c.values[j];
    const std::string unit = c.units.size() > j ? trim(c.units[j]) : "";
    double scale = unit.empty() ? 1.0 : detail::seconds_per(unit);
    if (!(scale > 0.0))
      throw LabDataError(file + ": the time column '" + c.names[j] + "' is in '" + check::printable(unit) +
                         "', not a unit of time (s, ms, us, min)");
    std::string what = "column '" + c.names[j] + "'" + (unit.empty() ? "" : " [" + unit + "]");
    if (unit.empty() && is_sample_index(c.names[j])) {
      const double dt = c.header_dt_s > 0.0 ? c.header_dt_s : spec.sample_rate_hz > 0.0 ? 1.0 / spec.sample_rate_hz : 0.0;
      if (!(dt > 0.0))
        throw LabDataError(file + ": the time column '" + c.names[j] +
                           "' counts samples, and neither the header nor identify.sample_rate_hz gives their interval");
      scale = dt;
      what += " times " + (c.header_dt_s > 0.0 ? "the header's " + c.header_dt_key : std::string("1 / identify.sample_rate_hz"));
    }
    for (double& v : t) v *= scale;
    n = t.size();
    if (n < 2) throw LabDataError(file + ": " + std::to_string(n) + " samples: too short to be a record");
    std::vector<double> dt(n - 1);
    for (std::size_t i = 1; i < n; ++i) {
      if (!std::isfinite(t[i]) || !std::isfinite(t[i - 1]))
        throw LabDataError(file + ": time '" + c.names[j] + "' is not finite at " + sample_at(std::isfinite(t[i - 1]) ? i : i - 1, c));
      if (!(t[i] > t[i - 1]))
        throw LabDataError(file + ": time '" + c.names[j] + "' is not increasing at " + sample_at(i, c) + " (t = " +
                           fmt(t[i]) + " s after " + fmt(t[i - 1]) + " s)");
      dt[i - 1] = t[i] - t[i - 1];
    }
    std::vector<double> sorted = dt;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double step = sorted[sorted.size() / 2];
    double ss = 0.0;
    for (std::size_t i = 0; i < dt.size(); ++i) {
      const double dev = (dt[i] - step) / step;
      if (dev > 0.5)
        throw LabDataError(file + ": time '" + c.names[j] + "' has a gap of " + fmt(dt[i]) + " s (the step is " + fmt(step) +
                           " s) before " + sample_at(i + 1, c));
      ss += dev * dev;
      r.jitter_worst = std::max(r.jitter_worst, std::abs(dev));
    }
    r.jitter_rms = std::sqrt(ss / static_cast<double>(dt.size()));
    r.fs_hz = 1.0 / step;
    r.time_source = what;
  } else if (from_header) {
    r.fs_hz = 1.0 / c.header_dt_s;
    r.time_source = "the header's " + c.header_dt_key + " (" + fmt(c.header_dt_s) + " s)";
    check_sample_numbers(c, file);
  } else {
    if (!(spec.sample_rate_hz > 0.0))
      throw LabDataError(file + ": no time channel, so identify.sample_rate_hz must be given (> 0)");
    r.fs_hz = spec.sample_rate_hz;
    r.time_source = "identify.sample_rate_hz";
  }
  if (n < 2) throw LabDataError(file + ": " + std::to_string(n) + " samples: too short to be a record");
  if (!(r.fs_hz >= kMinLabRateHz * (1.0 - 1e-6) && r.fs_hz <= kMaxLabRateHz * (1.0 + 1e-6)))
    throw LabDataError(file + ": sample rate " + fmt(r.fs_hz) + " Hz is outside " + fmt(kMinLabRateHz) + " Hz to " +
                       fmt(kMaxLabRateHz) + " Hz");
  r.samples = n;
  std::map<std::size_t, std::string> column_of;  // column index -> the channel reading it
  for (const ChannelSpec& s : spec.channels) {
    const std::size_t j = column_index(c, s.column, file, "channel '" + s.name + "'");
    if (const auto [it, fresh] = column_of.emplace(j, s.name); !fresh)
      throw LabDataError(file + ": channels '" + it->second + "' and '" + s.name + "' both read column '" + c.names[j] +
                         "': give each channel its own column");
    if (is_text(c, j))
      throw LabDataError(file + ": channel '" + s.name + "' reads column '" + c.names[j] +
                         "', which holds text (events or comments), not numbers");
    if (c.values[j].size() != n)
      throw LabDataError(file + ": channel '" + s.name + "' has " + std::to_string(c.values[j].size()) +
                         " samples where the time has " + std::to_string(n));
    LabChannel ch;
    ch.name = s.name;
    ch.column = c.names[j];
    ch.role = s.role;
    ch.unit = s.unit.empty() ? c.units[j] : s.unit;
    if (ch.unit.empty())
      throw LabDataError(file + ": channel '" + s.name + "' has no unit: give identify.channels." + s.name +
                         ".unit (the file states none)");
    Unit u;
    try {
      u = parse_unit(ch.unit);
    } catch (const LabDataError& e) {
      throw LabDataError("channel '" + s.name + "': " + e.what());
    }
    ch.quantity = u.quantity;
    // A sensor recorded in volts (as a DAQ records every channel): its scale is its
    // calibration, in SI units of its role's quantity per volt.
    if (u.quantity == Quantity::kDrive && s.role != Role::kDrive && s.role != Role::kReference)
      ch.quantity = quantity_of(s.role);
    if (ch.quantity != quantity_of(s.role) && s.role != Role::kReference)
      throw LabDataError("channel '" + s.name + "': unit '" + ch.unit + "' measures " + to_string(u.quantity) +
                         "; a channel of role " + to_string(s.role) + " needs a unit of " + to_string(quantity_of(s.role)));
    if (!std::isfinite(s.scale) || !(std::abs(s.scale) >= kMinScale && std::abs(s.scale) <= kMaxScale))
      throw LabDataError("identify.channels." + s.name + ".scale = " + fmt(s.scale) + " must be finite, with a magnitude in [" +
                         fmt(kMinScale) + ", " + fmt(kMaxScale) + "]");
    ch.si.resize(n);
    for (std::size_t i = 0; i < n; ++i) ch.si[i] = c.values[j][i] * s.scale * u.to_si;
    check_channel(ch, c.values[j], s.range, c, file);
    ch.detrend = s.detrend.value_or(default_detrend(s.role));
    if (ch.detrend != Detrend::kNone) {
      const double first = ch.si[0], second = ch.si[1];
      remove_trend(ch.si.data(), n, ch.detrend);
      ch.offset = first - ch.si[0];
      ch.slope_per_s = ((second - ch.si[1]) - ch.offset) * r.fs_hz;
    }
    r.channels.push_back(std::move(ch));
  }
  return r;
}

std::string resolve_format(const LabDataSpec& spec) {
  std::string f = lower(spec.format);
  if (f == "auto") {
    const std::string ext = lower(spec.file.extension().string());
    return ext == ".mat"                    ? "mat"
           : ext == ".csv"                  ? "csv"
           : ext == ".lvm"                  ? "lvm"
           : ext == ".h5" || ext == ".hdf5" ? "h5"
                                            : "mts";
  }
  if (f != "csv" && f != "mts" && f != "mat" && f != "lvm" && f != "h5")
    throw LabDataError("identify.format '" + check::printable(spec.format) + "' is not one of auto, csv, mts, lvm, mat, h5");
  return f;
}

}  // namespace

const char* to_string(Quantity q) noexcept {
  switch (q) {
    case Quantity::kLength: return "length";
    case Quantity::kAcceleration: return "acceleration";
    case Quantity::kForce: return "force";
    case Quantity::kPressure: return "pressure";
    case Quantity::kDrive: return "drive";
  }
  return "?";
}

const char* si_unit(Quantity q) noexcept {
  switch (q) {
    case Quantity::kLength: return "m";
    case Quantity::kAcceleration: return "m/s^2";
    case Quantity::kForce: return "N";
    case Quantity::kPressure: return "Pa";
    case Quantity::kDrive: return "1";
  }
  return "?";
}

Unit parse_unit(std::string_view text) {
  static const std::map<std::string, Unit> units{
      {"m", {Quantity::kLength, 1.0}},
      {"mm", {Quantity::kLength, 1e-3}},
      {"cm", {Quantity::kLength, 1e-2}},
      {"um", {Quantity::kLength, 1e-6}},
      {"m/s2", {Quantity::kAcceleration, 1.0}},
      {"m/s^2", {Quantity::kAcceleration, 1.0}},
      {"cm/s2", {Quantity::kAcceleration, 1e-2}},
      {"cm/s^2", {Quantity::kAcceleration, 1e-2}},
      {"mm/s2", {Quantity::kAcceleration, 1e-3}},
      {"mm/s^2", {Quantity::kAcceleration, 1e-3}},
      {"g", {Quantity::kAcceleration, kStandardGravity}},
      {"n", {Quantity::kForce, 1.0}},
      {"kn", {Quantity::kForce, 1e3}},
      {"mn", {Quantity::kForce, 1e6}},
      {"pa", {Quantity::kPressure, 1.0}},
      {"kpa", {Quantity::kPressure, 1e3}},
      {"mpa", {Quantity::kPressure, 1e6}},
      {"bar", {Quantity::kPressure, 1e5}},
      {"psi", {Quantity::kPressure, 6894.757293168}},
      {"v", {Quantity::kDrive, 1.0}},
      {"mv", {Quantity::kDrive, 1e-3}},
      {"1", {Quantity::kDrive, 1.0}},
      // The words and spellings labs' exports use.
      {"meter", {Quantity::kLength, 1.0}}, {"meters", {Quantity::kLength, 1.0}}, {"metre", {Quantity::kLength, 1.0}},
      {"metres", {Quantity::kLength, 1.0}}, {"millimeter", {Quantity::kLength, 1e-3}},
      {"millimeters", {Quantity::kLength, 1e-3}}, {"millimetre", {Quantity::kLength, 1e-3}},
      {"millimetres", {Quantity::kLength, 1e-3}}, {"centimeter", {Quantity::kLength, 1e-2}},
      {"centimeters", {Quantity::kLength, 1e-2}}, {"centimetre", {Quantity::kLength, 1e-2}},
      {"centimetres", {Quantity::kLength, 1e-2}}, {"micrometer", {Quantity::kLength, 1e-6}},
      {"micrometers", {Quantity::kLength, 1e-6}}, {"micron", {Quantity::kLength, 1e-6}},
      {"microns", {Quantity::kLength, 1e-6}}, {"in", {Quantity::kLength, 0.0254}}, {"inch", {Quantity::kLength, 0.0254}},
      {"inches", {Quantity::kLength, 0.0254}},
      {"m/s/s", {Quantity::kAcceleration, 1.0}}, {"m/sec^2", {Quantity::kAcceleration, 1.0}},
      {"m/sec2", {Quantity::kAcceleration, 1.0}}, {"m/sec/sec", {Quantity::kAcceleration, 1.0}},
      {"cm/s/s", {Quantity::kAcceleration, 1e-2}}, {"cm/sec^2", {Quantity::kAcceleration, 1e-2}},
      {"cm/sec2", {Quantity::kAcceleration, 1e-2}}, {"cm/sec/sec", {Quantity::kAcceleration, 1e-2}},
      {"gal", {Quantity::kAcceleration, 1e-2}}, {"mm/s/s", {Quantity::kAcceleration, 1e-3}},
      {"mm/sec^2", {Quantity::kAcceleration, 1e-3}}, {"in/s^2", {Quantity::kAcceleration, 0.0254}},
      {"in/s2", {Quantity::kAcceleration, 0.0254}}, {"in/sec^2", {Quantity::kAcceleration, 0.0254}},
      {"g's", {Quantity::kAcceleration, kStandardGravity}}, {"gs", {Quantity::kAcceleration, kStandardGravity}},
      {"newton", {Quantity::kForce, 1.0}}, {"newtons", {Quantity::kForce, 1.0}}, {"kilonewton", {Quantity::kForce, 1e3}},
      {"kilonewtons", {Quantity::kForce, 1e3}}, {"lbf", {Quantity::kForce, 4.4482216152605}},
      {"kip", {Quantity::kForce, 4448.2216152605}}, {"kips", {Quantity::kForce, 4448.2216152605}},
      {"pascal", {Quantity::kPressure, 1.0}}, {"pascals", {Quantity::kPressure, 1.0}},
      {"kilopascal", {Quantity::kPressure, 1e3}}, {"kilopascals", {Quantity::kPressure, 1e3}},
      {"megapascal", {Quantity::kPressure, 1e6}}, {"megapascals", {Quantity::kPressure, 1e6}},
      {"ksi", {Quantity::kPressure, 6894757.293168}},
      {"volt", {Quantity::kDrive, 1.0}}, {"volts", {Quantity::kDrive, 1.0}}, {"millivolt", {Quantity::kDrive, 1e-3}},
      {"millivolts", {Quantity::kDrive, 1e-3}},
  };
  std::string key = lower(trim(text));
  if (key.rfind("\xc2\xb5", 0) == 0) key = "u" + key.substr(2);  // the micro sign: um
  // "mN" would read as meganewton after lowering; refuse the ambiguity.
  if (trim(text) == "mN") throw LabDataError("unit 'mN' is ambiguous here; write N with a scale of 1e-3");
  if (auto it = units.find(key); it != units.end()) return it->second;
  throw LabDataError("unit '" + std::string(text) +
                     "' does not parse (known: m, mm, cm, um, in; m/s2, cm/s2, mm/s2, in/s2, g, gal; N, kN, MN, lbf, "
                     "kip; Pa, kPa, MPa, bar, psi, ksi; V, mV, 1; and their words: millimeters, volts...)");
}

Detrend parse_detrend(std::string_view text) {
  if (text == "mean") return Detrend::kMean;
  if (text == "linear") return Detrend::kLinear;
  if (text == "none") return Detrend::kNone;
  throw LabDataError("detrend '" + check::printable(std::string(text)) + "' is not one of mean, linear, none");
}

const char* to_string(Detrend d) noexcept {
  switch (d) {
    case Detrend::kNone: return "none";
    case Detrend::kMean: return "mean";
    case Detrend::kLinear: return "linear";
  }
  return "?";
}

Detrend default_detrend(Role r) noexcept {
  return r == Role::kDrive || r == Role::kReference ? Detrend::kNone : Detrend::kMean;
}

Role parse_role(std::string_view text) {
  static const std::map<std::string, Role> roles{{"drive", Role::kDrive},
                                                 {"displacement", Role::kDisplacement},
                                                 {"acceleration", Role::kAcceleration},
                                                 {"delta_p", Role::kDeltaP},
                                                 {"force", Role::kForce},
                                                 {"reference", Role::kReference}};
  if (auto it = roles.find(std::string(text)); it != roles.end()) return it->second;
  throw LabDataError("role '" + std::string(text) +
                     "' is not one of drive, displacement, acceleration, delta_p, force, reference");
}

const char* to_string(Role r) noexcept {
  switch (r) {
    case Role::kDrive: return "drive";
    case Role::kDisplacement: return "displacement";
    case Role::kAcceleration: return "acceleration";
    case Role::kDeltaP: return "delta_p";
    case Role::kForce: return "force";
    case Role::kReference: return "reference";
  }
  return "?";
}

Quantity quantity_of(Role r) noexcept {
  switch (r) {
    case Role::kDrive: return Quantity::kDrive;
    case Role::kDisplacement: return Quantity::kLength;
    case Role::kAcceleration: return Quantity::kAcceleration;
    case Role::kDeltaP: return Quantity::kPressure;
    case Role::kForce: return Quantity::kForce;
    case Role::kReference: return Quantity::kAcceleration;
  }
  return Quantity::kDrive;
}

const LabChannel& LabRecord::channel(const std::string& name) const {
  for (const LabChannel& c : channels)
    if (c.name == name) return c;
  std::string have;
  for (const LabChannel& c : channels) have += (have.empty() ? "" : ", ") + c.name;
  throw LabDataError("no channel '" + name + "' in identify.channels (there are: " + (have.empty() ? "none" : have) + ")");
}

LabRecord parse_lab_text(const LabDataSpec& spec, std::string_view text, const std::string& format) {
  const std::string file = spec.file.string();
  if (format != "csv" && format != "mts" && format != "lvm")
    throw LabDataError(file + ": '" + check::printable(format) + "' is not a text format (csv, mts, lvm)");
  const Columns c = format == "csv" ? detail::parse_csv(text, file)
                    : format == "lvm" ? detail::parse_lvm(text, file)
                                      : detail::parse_export(text, file);
  return assemble(spec, c, file, format);
}

LabRecord read_lab_data(const LabDataSpec& spec) {
  const std::string file = spec.file.string();
  if (spec.file.empty()) throw LabDataError("identify.data: no record file given");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(spec.file, ec))
    throw LabDataError(file + ": no such file" + data_search_text(spec.file));
  if (spec.channels.empty()) throw LabDataError("identify.channels: no channel given");
  const std::string format = resolve_format(spec);
  if (format == "mat") {
    // The time: a plain variable named time_column, else ("time" or "X") the dSPACE X.Data.
    std::vector<std::string> wanted;
    for (const ChannelSpec& s : spec.channels) wanted.push_back(s.column);
    if (!spec.time_column.empty()) wanted.push_back(spec.time_column);
    const Columns c = read_mat(spec, wanted, file);
    return assemble(spec, c, file, format);
  }
  if (format == "h5") {
    std::vector<std::string> wanted;
    for (const ChannelSpec& s : spec.channels) wanted.push_back(s.column);
    if (!spec.time_column.empty()) wanted.push_back(spec.time_column);
    return assemble(spec, detail::read_h5(spec, wanted, file), file, format);
  }
  try {
    check_file_size(spec.file, kMaxLabTextBytes, "record");
  } catch (const std::runtime_error& e) {
    throw LabDataError(e.what());
  }
  std::ifstream in(spec.file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in && !in.eof()) throw LabDataError(file + ": cannot be read");
  return parse_lab_text(spec, ss.str(), format);
}

void check_excitation(const std::vector<double>& input, double fs_hz, double f_lo_hz, double f_hi_hz,
                      const std::string& input_name, const std::string& why) {
  std::size_t L = 1;
  while (L * 2 <= input.size() / 4 && static_cast<double>(L) < 8.0 * fs_hz / std::max(f_lo_hz, 1e-3)) L *= 2;
  if (L < 64) throw LabDataError("input '" + input_name + "': " + std::to_string(input.size()) + " samples: too short for " + why);
  const FrfEstimate e = h1_estimate(input, input, fs_hz, L);
  const double df = fs_hz / static_cast<double>(L);
  // Third-octave bands from f_lo to f_hi; each must hold at least one bin.
  std::vector<std::pair<double, double>> bands;  // (centre, mean PSD)
  for (double f = f_lo_hz; f < f_hi_hz * 0.999; f *= std::pow(2.0, 1.0 / 3.0)) {
    const double a = f, b = std::min(f * std::pow(2.0, 1.0 / 3.0), f_hi_hz);
    double sum = 0.0;
    int n = 0;
    for (std::size_t k = 1; k < e.f_hz.size(); ++k)
      if (e.f_hz[k] >= a && e.f_hz[k] < b) sum += e.input_psd[k], ++n;
    if (n == 0 && b - a < df) continue;  // narrower than a bin: judged with its neighbours
    bands.emplace_back(std::sqrt(a * b), n ? sum / n : 0.0);
  }
  if (bands.empty()) return;
  double peak = 0.0;
  for (const auto& [_, p] : bands) peak = std::max(peak, p);
  if (!(peak > 0.0)) throw LabDataError("input '" + input_name + "' has no power in " + fmt(f_lo_hz) + "-" + fmt(f_hi_hz) + " Hz, which " + why + " needs");
  for (const auto& [fc, p] : bands)
    if (p < 1e-4 * peak)
      throw LabDataError("input '" + input_name + "' does not excite " + fmt(fc) + " Hz: its power there is " +
                         fmt(p > 0.0 ? -10.0 * std::log10(p / peak) : 999.0) + " dB below its strongest third-octave, and " +
                         why + " needs " + fmt(f_lo_hz) + "-" + fmt(f_hi_hz) + " Hz (excite the band, or narrow identify.band_hz)");
}

}  // namespace shakearray::identify
