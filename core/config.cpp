#include "shakearray/core/config.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <vector>

#include "shakearray/core/resources.hpp"
#include "shakearray/core/suggest.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {

// A TOML value flattened out of its table, with where it came from.
struct Value {
  enum class Kind { kBool, kInt, kFloat, kString, kArray };
  Kind kind = Kind::kFloat;
  double number = 0.0;  // kInt and kFloat
  bool flag = false;
  std::string text;
  std::vector<Value> items;
  std::string origin;  // "FILE:LINE" or "--set"
};

const char* kind_name(Value::Kind k) {
  switch (k) {
    case Value::Kind::kBool:
      return "a boolean";
    case Value::Kind::kInt:
      return "an integer";
    case Value::Kind::kFloat:
      return "a number";
    case Value::Kind::kString:
      return "a string";
    case Value::Kind::kArray:
      return "an array";
  }
  return "?";
}

std::string show(const Value& v) {
  switch (v.kind) {
    case Value::Kind::kBool:
      return v.flag ? "true" : "false";
    case Value::Kind::kInt:
    case Value::Kind::kFloat:
      return check::format_value(v.number);
    case Value::Kind::kString:
      return "\"" + v.text + "\"";
    case Value::Kind::kArray: {
      std::string s = "[";
      for (std::size_t i = 0; i < v.items.size(); ++i) s += (i ? ", " : "") + show(v.items[i]);
      return s + "]";
    }
  }
  return "?";
}

Value from_node(const toml::node& n, const std::string& key, const std::string& source) {
  Value v;
  v.origin = source + ":" + std::to_string(n.source().begin.line);
  if (auto b = n.as_boolean()) {
    v.kind = Value::Kind::kBool;
    v.flag = b->get();
  } else if (auto i = n.as_integer()) {
    v.kind = Value::Kind::kInt;
    v.number = static_cast<double>(i->get());
  } else if (auto f = n.as_floating_point()) {
    v.kind = Value::Kind::kFloat;
    v.number = f->get();
  } else if (auto s = n.as_string()) {
    v.kind = Value::Kind::kString;
    v.text = s->get();
  } else if (auto a = n.as_array()) {
    v.kind = Value::Kind::kArray;
    for (const auto& item : *a) {
      if (item.is_table())
        throw ConfigError("config key '" + key + "' (" + v.origin + "): tables inside arrays are not supported");
      v.items.push_back(from_node(item, key, source));
    }
  } else {
    throw ConfigError("config key '" + key + "' (" + v.origin + "): dates and times are not supported");
  }
  return v;
}

void flatten(const toml::table& t, const std::string& prefix, const std::string& source,
             std::map<std::string, Value>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table())
      flatten(*sub, key, source, out);
    else
      out[key] = from_node(node, key, source);
  }
}

std::map<std::string, Value> parse_toml(std::string_view text, const std::string& source) {
  try {
    const toml::table t = toml::parse(text, std::string_view(source));
    std::map<std::string, Value> flat;
    flatten(t, "", source, flat);
    return flat;
  } catch (const toml::parse_error& e) {
    throw ConfigError(source + ":" + std::to_string(e.source().begin.line) +
                      ": malformed TOML: " + std::string(e.description()));
  }
}

// Keys that are not in the default but may be given (the general specimen).
const std::map<std::string, Value::Kind>& optional_keys() {
  static const std::map<std::string, Value::Kind> keys{
      {"specimen.dofs", Value::Kind::kArray},
      {"specimen.attachments", Value::Kind::kArray},
      {"specimen.attachment_names", Value::Kind::kArray},
      {"specimen.mass_matrix_kg", Value::Kind::kArray},
      {"specimen.stiffness_matrix_n_per_m", Value::Kind::kArray},
      {"specimen.damping_matrix_n_s_per_m", Value::Kind::kArray},
  };
  return keys;
}

// A data file's path: as given if it exists or is absolute, else inside the shipped
// datasets/ folder (resources.hpp) if it is there; otherwise as given, so that reading it
// names it.
std::filesystem::path as_given_or_shipped(std::filesystem::path p) {
  std::error_code ec;
  if (p.is_relative() && !std::filesystem::exists(p, ec)) {
    try {
      const std::filesystem::path shipped = resource_dir("datasets") / p;
      if (std::filesystem::exists(shipped, ec)) return shipped;
    } catch (const std::runtime_error&) {
      // no datasets/ folder found
    }
  }
  return p;
}

// Validation errors (std::invalid_argument) surface as configuration errors.
template <class F>
auto rethrow_as_config_error(F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

}  // namespace

struct Config::Impl {
  std::map<std::string, Value> defaults;
  std::map<std::string, Value> values;

  Value::Kind expected_kind(const std::string& key) const {
    if (auto it = defaults.find(key); it != defaults.end()) return it->second.kind;
    return optional_keys().at(key);
  }

  [[noreturn]] void unknown_key(const std::string& key, const Value& v) const {
    std::vector<std::string> known;
    for (const auto& [k, _] : defaults) known.push_back(k);
    for (const auto& [k, _] : optional_keys()) known.push_back(k);
    throw ConfigError("unknown config key '" + key + "' (" + v.origin + ")" + did_you_mean(key, known));
  }

  void merge(const std::map<std::string, Value>& overlay) {
    for (const auto& [key, v] : overlay) {
      // [compensator] is open: its keys are the chosen compensator's parameters, checked
      // by the compensator registry.
      if (key.rfind("compensator.", 0) == 0 && key != "compensator.name") {
        if (v.kind == Value::Kind::kArray)
          throw ConfigError("config key '" + key + "' (" + v.origin +
                            "): a compensator parameter must be a number, "
                            "a string or a boolean");
        values[key] = v;
        continue;
      }
      // interlock.NAME.FIELD and fault.NAME.FIELD are open: checked by simulation_options().
      if (key.rfind("interlock.", 0) == 0 || key.rfind("fault.", 0) == 0) {
        if (v.kind == Value::Kind::kArray)
          throw ConfigError("config key '" + key + "' (" + v.origin +
                            "): an interlock's or fault's field is a string, a number or a boolean");
        values[key] = v;
        continue;
      }
      // identify.channels.NAME.FIELD is open too: the channels of a lab record, checked by
      // identify_section().
      if (key.rfind("identify.channels.", 0) == 0) {
        if (v.kind == Value::Kind::kArray)
          throw ConfigError("config key '" + key + "' (" + v.origin + "): a channel's field is a string or a number");
        values[key] = v;
        continue;
      }
      if (!defaults.contains(key) && !optional_keys().contains(key)) unknown_key(key, v);
      const Value::Kind want = expected_kind(key);
      Value given = v;
      // An integral number where an integer is wanted (array.tables = 2.0) is that integer.
      if (want == Value::Kind::kInt && v.kind == Value::Kind::kFloat && std::isfinite(v.number) &&
          v.number == std::floor(v.number) && std::abs(v.number) < 9.0e15)
        given.kind = Value::Kind::kInt;
      const bool ok = given.kind == want || (want == Value::Kind::kFloat && given.kind == Value::Kind::kInt) ||
                      (key == "specimen.attached_to" && given.kind == Value::Kind::kArray);
      if (!ok)
        throw ConfigError("config key '" + key + "' = " + show(v) + " (" + v.origin + ") must be " + kind_name(want) +
                          ", not " + kind_name(v.kind));
      values[key] = given;
    }
  }

  const Value* find(const std::string& key) const {
    auto it = values.find(key);
    return it == values.end() ? nullptr : &it->second;
  }
  const Value& get(const std::string& key) const {
    if (const Value* v = find(key)) return *v;
    throw ConfigError("config key '" + key + "' is required here");
  }
  double number(const std::string& key) const { return get(key).number; }
  std::string text(const std::string& key) const { return get(key).text; }
  bool flag(const std::string& key) const { return get(key).flag; }
  long integer(const std::string& key) const {
    const Value& v = get(key);
    if (v.kind != Value::Kind::kInt) throw ConfigError("config key '" + key + "' = " + show(v) + " must be an integer");
    return static_cast<long>(v.number);
  }
  std::vector<std::string> string_list(const std::string& key) const {
    const Value& v = get(key);
    std::vector<std::string> out;
    for (const Value& item : v.items) {
      if (item.kind != Value::Kind::kString)
        throw ConfigError("config key '" + key + "' = " + show(v) + " must be a list of strings");
      out.push_back(item.text);
    }
    return out;
  }
  Eigen::MatrixXd matrix(const std::string& key) const {
    const Value& v = get(key);
    const auto rows = static_cast<Eigen::Index>(v.items.size());
    const Eigen::Index cols = rows ? static_cast<Eigen::Index>(v.items[0].items.size()) : 0;
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const Value& row = v.items[static_cast<std::size_t>(i)];
      if (row.kind != Value::Kind::kArray || static_cast<Eigen::Index>(row.items.size()) != cols)
        throw ConfigError("config key '" + key + "' must be a rectangular array of arrays of numbers");
      for (Eigen::Index j = 0; j < cols; ++j) {
        const Value& x = row.items[static_cast<std::size_t>(j)];
        if (x.kind != Value::Kind::kFloat && x.kind != Value::Kind::kInt)
          throw ConfigError("config key '" + key + "' has a non-number entry " + show(x));
        m(i, j) = x.number;
      }
    }
    return m;
  }
  int table_index(const std::string& key, const std::string& name, int n_tables) const {
    int k = 0;
    const bool prefixed = name.starts_with("table");
    const char* first = name.data() + 5;
    const char* last = name.data() + name.size();
    const auto [ptr, ec] = prefixed ? std::from_chars(first, last, k) : std::from_chars(last, last, k);
    if (!prefixed || ec != std::errc() || ptr != last)
      throw ConfigError("config key '" + key + "': '" + name + "' is not a table name (table1 ... table" +
                        std::to_string(n_tables) + ")");
    if (k < 1 || k > n_tables)
      throw ConfigError("config key '" + key + "': " + name +
                        " does not exist (array.tables = " + std::to_string(n_tables) + ")");
    return k - 1;
  }
};

Config::Config() : impl_(std::make_unique<Impl>()) {
  impl_->defaults = parse_toml(builtin_default_toml(), "built-in default");
  impl_->values = impl_->defaults;
}
Config::~Config() = default;
Config::Config(const Config& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
Config& Config::operator=(const Config& o) {
  if (this != &o) *impl_ = *o.impl_;
  return *this;
}

Config Config::without_specimen() const {
  Config c(*this);
  for (auto it = c.impl_->values.begin(); it != c.impl_->values.end();) {
    if (it->first.rfind("specimen.", 0) == 0) {
      const auto d = c.impl_->defaults.find(it->first);
      if (d == c.impl_->defaults.end()) {
        it = c.impl_->values.erase(it);
        continue;
      }
      it->second = d->second;
    }
    ++it;
  }
  c.set("specimen.model=none");
  return c;
}

void Config::merge_text(std::string_view toml, const std::string& source) { impl_->merge(parse_toml(toml, source)); }

void Config::merge_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError("config file '" + path.string() + "' does not exist or is not a file");
  try {
    const toml::table t = toml::parse_file(path.string());
    std::map<std::string, Value> flat;
    flatten(t, "", path.string(), flat);
    impl_->merge(flat);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path.string() + ":" + std::to_string(e.source().begin.line) +
                      ": malformed TOML: " + std::string(e.description()));
  }
}

namespace {
// A key of the plant's model: what a model file (fit.toml) and simulate.change may set.
bool is_model_key(const std::string& key) {
  const std::string section = key.substr(0, key.find('.'));
  return section == "table" || section == "valve" || section == "sensor" || section == "specimen";
}

void check_model_fragment(const std::map<std::string, Value>& flat, const std::string& source) {
  if (flat.empty())
    throw ConfigError(source +
                      " sets no model key: a model file needs [table], [valve], [sensor] or [specimen] keys "
                      "(a transfer fit's fit.toml, or one whose parameters were all unidentifiable, has none)");
  for (const auto& kv : flat) {
    if (!is_model_key(kv.first))
      throw ConfigError(source + ": '" + kv.first +
                        "' is not a model key (a model file sets [table], [valve], [sensor] and [specimen] only)");
  }
}
}  // namespace

void Config::merge_model_text(std::string_view toml, const std::string& source) {
  const std::map<std::string, Value> flat = parse_toml(toml, source);
  check_model_fragment(flat, source);
  impl_->merge(flat);
}

void Config::merge_model_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError("model file '" + path.string() + "' does not exist or is not a file");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw ConfigError("model file '" + path.string() + "' cannot be read");
  merge_model_text(text, path.string());
}

void Config::set(std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw ConfigError("--set '" + std::string(assignment) + "' must have the form key=value");
  const std::string key(assignment.substr(0, eq));
  const std::string value(assignment.substr(eq + 1));
  std::map<std::string, Value> one;
  try {
    const std::string doc = "v = " + value;
    const toml::table t = toml::parse(std::string_view(doc), std::string_view("--set"));
    one[key] = from_node(*t.get("v"), key, "--set");
  } catch (const toml::parse_error&) {
    // A number too large for a double (1e309) is not a word.
    errno = 0;
    char* end = nullptr;
    (void)std::strtod(value.c_str(), &end);
    if (!value.empty() && end == value.c_str() + value.size() && errno == ERANGE)
      throw ConfigError("config key '" + key + "' = " + value +
                        " (--set) is beyond the range of a number (|x| up to about 1.8e308)");
    Value v;  // a bare word, e.g. specimen.model=none
    v.kind = Value::Kind::kString;
    v.text = value;
    one[key] = v;
  }
  one[key].origin = "--set";
  impl_->merge(one);
}

ModelParams Config::model() const {
  const Impl& c = *impl_;
  ModelParams p;
  const long n = c.integer("array.tables");
  if (n < 1 || n > 64) throw ConfigError("array.tables = " + std::to_string(n) + " must be in [1, 64]");
  const int N = static_cast<int>(n);

  TableParams t;
  t.mass_kg = c.number("table.mass_kg");
  t.piston_area_m2 = c.number("table.piston_area_m2");
  t.oil_volume_m3 = c.number("table.oil_volume_m3");
  t.bulk_modulus_pa = c.number("table.bulk_modulus_pa");
  t.flow_pressure_coefficient_m5_per_n_s = c.number("table.flow_pressure_coefficient_m5_per_n_s");
  t.leakage_coefficient_m5_per_n_s = c.number("table.leakage_coefficient_m5_per_n_s");
  t.flow_gain_m3_per_s = c.number("table.flow_gain_m3_per_s");
  t.stroke_m = c.number("table.stroke_m");
  t.valve = {c.number("valve.natural_frequency_hz"), c.number("valve.damping_ratio")};
  t.sensor = {c.number("sensor.natural_frequency_hz"), c.number("sensor.damping_ratio")};
  p.tables.assign(static_cast<std::size_t>(N), t);

  p.tvc.ka_ref_s2_per_m = c.number("tvc.ka_ref_s2_per_m");
  p.tvc.kv_ref_s_per_m = c.number("tvc.kv_ref_s_per_m");
  p.tvc.kd_ref_per_m = c.number("tvc.kd_ref_per_m");
  p.tvc.ka_fb_s2_per_m = c.number("tvc.ka_fb_s2_per_m");
  p.tvc.kv_fb_s_per_m = c.number("tvc.kv_fb_s_per_m");
  p.tvc.kd_fb_per_m = c.number("tvc.kd_fb_per_m");
  p.compensator_sensor_errors.acceleration = c.number("sensors.compensator_acceleration_error");
  p.compensator_sensor_errors.force = c.number("sensors.compensator_force_error");

  const std::string model = c.text("specimen.model");
  // Keys of one specimen model set for another would be ignored: refused, naming them.
  const auto refuse_foreign = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (const Value* v = c.find(k); v && v->origin.rfind("built-in default", 0) != 0)
        throw ConfigError("config key '" + std::string(k) + "' (" + v->origin + ") is set but specimen.model = \"" +
                          model + "\", which does not use it");
  };
  if (model != "lumped")
    refuse_foreign(
        {"specimen.mass_kg", "specimen.natural_frequency_hz", "specimen.damping_ratio", "specimen.attached_to"});
  if (model != "matrices")
    refuse_foreign({"specimen.dofs", "specimen.attachments", "specimen.attachment_names", "specimen.mass_matrix_kg",
                    "specimen.stiffness_matrix_n_per_m", "specimen.damping_matrix_n_s_per_m"});
  if (model == "lumped") {
    LumpedSpecimen ls;
    ls.mass_kg = c.number("specimen.mass_kg");
    ls.natural_frequency_hz = c.number("specimen.natural_frequency_hz");
    ls.damping_ratio = c.number("specimen.damping_ratio");
    ls.tables.clear();
    const Value& at = c.get("specimen.attached_to");
    if (at.kind == Value::Kind::kString) {
      if (at.text != "all")
        throw ConfigError("config key 'specimen.attached_to' = " + show(at) + " must be \"all\" or a list of tables");
      for (int i = 0; i < N; ++i) ls.tables.push_back(i);
    } else {
      for (const std::string& name : c.string_list("specimen.attached_to"))
        ls.tables.push_back(c.table_index("specimen.attached_to", name, N));
    }
    rethrow_as_config_error([&] {
      ls.validate(N);
      return 0;
    });
    p.lumped = ls;
    p.specimen = ls.to_specimen();
  } else if (model == "none") {
    p.lumped.reset();
    p.specimen = Specimen{};
    p.specimen.mass_kg.resize(0, 0);
    p.specimen.stiffness_n_per_m.resize(0, 0);
    p.specimen.damping_n_s_per_m.resize(0, 0);
  } else if (model == "matrices") {
    p.lumped.reset();
    Specimen& s = p.specimen;
    s = Specimen{};
    s.dof_names = c.string_list("specimen.dofs");
    for (const std::string& name : c.string_list("specimen.attachments")) {
      s.attachment_tables.push_back(c.table_index("specimen.attachments", name, N));
      s.attachment_names.push_back(name);
    }
    if (c.find("specimen.attachment_names")) s.attachment_names = c.string_list("specimen.attachment_names");
    s.mass_kg = c.matrix("specimen.mass_matrix_kg");
    s.stiffness_n_per_m = c.matrix("specimen.stiffness_matrix_n_per_m");
    s.damping_n_s_per_m = c.matrix("specimen.damping_matrix_n_s_per_m");
  } else {
    throw ConfigError("config key 'specimen.model' = \"" + model +
                      "\" must be one of \"lumped\", \"matrices\", \"none\"");
  }
  rethrow_as_config_error([&] {
    p.validate();
    return 0;
  });
  return p;
}

void FrequencyGrid::validate() const {
  check::positive("freq", "f_min_hz", f_min_hz);
  check::finite("freq", "f_max_hz", f_max_hz);
  if (f_min_hz < 1e-6) check::fail("freq", "f_min_hz", f_min_hz, "must be >= 1e-06");
  if (!(f_max_hz > f_min_hz)) check::fail("freq", "f_max_hz", f_max_hz, "must be > freq.f_min_hz");
  if (points < 2 || points > 1000000) check::fail("freq", "points", points, "must be in [2, 1000000]");
}

FrequencyGrid Config::frequency_grid() const {
  FrequencyGrid g;
  g.f_min_hz = impl_->number("freq.f_min_hz");
  g.f_max_hz = impl_->number("freq.f_max_hz");
  const long pts = impl_->integer("freq.points");
  if (pts < 2 || pts > 1000000) throw ConfigError("freq.points = " + std::to_string(pts) + " must be in [2, 1000000]");
  g.points = static_cast<int>(pts);
  rethrow_as_config_error([&] {
    g.validate();
    return 0;
  });
  return g;
}

RecordSpec Config::record_spec() const {
  const Impl& c = *impl_;
  RecordSpec r;
  r.path = as_given_or_shipped(c.text("simulate.record"));
  r.format = c.text("simulate.record_format");
  r.unit = c.text("simulate.record_unit");
  r.unit_from_user = c.get("simulate.record_unit").origin.rfind("built-in default", 0) != 0;
  r.column = c.text("simulate.record_column");
  r.dt_s = c.number("simulate.record_dt_s");
  if (!(r.dt_s >= 0.0) || !std::isfinite(r.dt_s))
    throw ConfigError("simulate.record_dt_s = " + check::format_value(r.dt_s) + " must be a finite number >= 0");
  if (!r.unit.empty()) rethrow_as_config_error([&] { return parse_acceleration_unit(r.unit); });
  return r;
}

MotionProcessing Config::motion_processing() const {
  const Impl& c = *impl_;
  MotionProcessing m;
  m.amplitude_scale = c.number("simulate.amplitude_scale");
  m.time_scale = c.number("simulate.time_scale");
  m.taper_s = c.number("simulate.taper_s");
  m.pad_s = c.number("simulate.pad_s");
  m.baseline_correction = c.flag("simulate.baseline_correction");
  rethrow_as_config_error([&] {
    m.validate();
    return 0;
  });
  return m;
}

SimulationOptions Config::simulation_options() const {
  const Impl& c = *impl_;
  SimulationOptions o;
  auto count = [&](const std::string& key, long lo, long hi) {
    const long v = c.integer(key);
    if (v < lo || v > hi)
      throw ConfigError(key + " = " + std::to_string(v) + " must be in [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
    return static_cast<int>(v);
  };
  o.sample_rate_hz = c.number("simulate.sample_rate_hz");
  o.delay_samples = count("simulate.delay_samples", 0, 64);
  o.valve_flow_nonlinearity = c.flag("simulate.valve_flow_nonlinearity");
  o.supply_pressure_pa = c.number("simulate.supply_pressure_pa");
  o.rk4_substeps = count("simulate.rk4_substeps", 1, 64);
  o.drive_saturation = c.flag("simulate.drive_saturation");
  o.drive_limit = c.number("simulate.drive_limit");
  o.stroke_limit = c.flag("simulate.stroke_limit");
  o.stroke_m = c.number("table.stroke_m");
  o.sensor_noise = c.flag("simulate.sensor_noise");
  o.noise_displacement_m = c.number("simulate.noise_displacement_m");
  o.noise_velocity_m_s = c.number("simulate.noise_velocity_m_s");
  o.noise_acceleration_m_s2 = c.number("simulate.noise_acceleration_m_s2");
  const long seed = c.integer("simulate.seed");
  if (seed < 0) throw ConfigError("simulate.seed = " + std::to_string(seed) + " must be >= 0");
  o.seed = static_cast<std::uint64_t>(seed);
  o.adc_bits = count("simulate.adc_bits", 0, 32);
  o.adc_range_displacement_m = c.number("simulate.adc_range_displacement_m");
  o.adc_range_velocity_m_s = c.number("simulate.adc_range_velocity_m_s");
  o.adc_range_acceleration_m_s2 = c.number("simulate.adc_range_acceleration_m_s2");
  o.safety = safety_options();
  rethrow_as_config_error([&] {
    o.validate();
    if (!o.safety.interlocks.empty() || !o.safety.faults.empty()) o.safety.validate(model().n_tables());
    return 0;
  });
  return o;
}

namespace {

// NAME -> FIELD -> value of the keys PREFIX.NAME.FIELD; a key of another shape is refused.
std::map<std::string, std::map<std::string, const Value*>> named_sections(const std::map<std::string, Value>& values,
                                                                          const std::string& prefix,
                                                                          const std::string& what) {
  std::map<std::string, std::map<std::string, const Value*>> out;
  for (const auto& kv : values) {
    const std::string& k = kv.first;
    if (k.rfind(prefix, 0) != 0) continue;
    const std::string rest = k.substr(prefix.size());
    const std::size_t dot = rest.find('.');
    if (dot == std::string::npos || dot == 0 || rest.find('.', dot + 1) != std::string::npos)
      throw ConfigError("config key '" + k + "' (" + kv.second.origin + "): " + what);
    out[rest.substr(0, dot)][rest.substr(dot + 1)] = &kv.second;
  }
  return out;
}

// The fields of one [interlock.NAME] or [fault.NAME] table, read with their types checked.
class Fields {
 public:
  Fields(std::string where, const std::map<std::string, const Value*>& fields, std::vector<std::string> known)
      : where_(std::move(where)), fields_(fields) {
    for (const auto& [f, v] : fields_)
      if (std::find(known.begin(), known.end(), f) == known.end()) {
        std::string list;
        for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
        throw ConfigError("config key '" + where_ + "." + f + "' (" + v->origin + ") is not a field here" +
                          did_you_mean(f, known) + " (known: " + list + ")");
      }
  }
  [[nodiscard]] bool has(const std::string& f) const { return fields_.contains(f); }
  [[nodiscard]] std::string text(const std::string& f, const std::string& fallback) const {
    const Value* v = find(f);
    if (!v) return fallback;
    if (v->kind != Value::Kind::kString) wrong(f, *v, "a string");
    return v->text;
  }
  [[nodiscard]] double number(const std::string& f, double fallback) const {
    const Value* v = find(f);
    if (!v) return fallback;
    if (v->kind != Value::Kind::kFloat && v->kind != Value::Kind::kInt) wrong(f, *v, "a number");
    return v->number;
  }
  [[nodiscard]] long integer(const std::string& f, long fallback) const {
    const Value* v = find(f);
    if (!v) return fallback;
    if (!(v->kind == Value::Kind::kInt ||
          (v->kind == Value::Kind::kFloat && v->number == std::floor(v->number) && std::abs(v->number) < 9e15)))
      wrong(f, *v, "an integer");
    return static_cast<long>(v->number);
  }
  [[nodiscard]] const std::string& where() const noexcept { return where_; }

 private:
  [[nodiscard]] const Value* find(const std::string& f) const {
    const auto it = fields_.find(f);
    return it == fields_.end() ? nullptr : it->second;
  }
  [[noreturn]] void wrong(const std::string& f, const Value& v, const char* want) const {
    throw ConfigError("config key '" + where_ + "." + f + "' = " + show(v) + " (" + v.origin + ") must be " + want);
  }
  std::string where_;
  const std::map<std::string, const Value*>& fields_;
};

}  // namespace

SafetyOptions Config::safety_options() const {
  const Impl& c = *impl_;
  SafetyOptions o;
  o.stop_ramp_s = c.number("safety.stop_ramp_s");
  o.after_stop_s = c.number("safety.after_stop_s");
  FallbackRule& f = o.fallback;
  f.enabled = c.flag("safety.fallback");
  f.ramp_s = c.number("safety.fallback_ramp_s");
  f.frozen_s = c.number("safety.fallback_frozen_s");
  f.window_s = c.number("safety.fallback_window_s");
  f.consistency_m_s = c.number("safety.fallback_consistency_m_s");
  f.consistency_rel = c.number("safety.fallback_consistency_rel");
  f.acceleration_slew_m_s3 = c.number("safety.fallback_acceleration_slew_m_s3");
  rethrow_as_config_error([&] {
    for (const auto& [name, fields] :
         named_sections(c.values, "interlock.", "an interlock is [interlock.NAME] with signal, limit, action, table")) {
      const Fields in("interlock." + name, fields, {"signal", "limit", "action", "table"});
      if (!in.has("signal") || !in.has("limit")) throw ConfigError(in.where() + " needs a signal and a limit");
      InterlockLimit l;
      l.name = name;
      l.signal = parse_interlock_signal(in.text("signal", ""), in.where() + ".signal");
      l.limit = in.number("limit", 0.0);
      l.action = parse_interlock_action(in.text("action", "indicate"), in.where() + ".action");
      l.table = static_cast<int>(std::clamp(in.integer("table", 0), -1L, 100000L));
      o.interlocks.push_back(l);
    }
    for (const auto& [name, fields] :
         named_sections(c.values, "fault.", "a fault is [fault.NAME] with table, sensor, type, ...")) {
      const Fields in("fault." + name, fields,
                      {"table", "sensor", "type", "mode", "onset_s", "duration_s", "value", "amplitude", "rate",
                       "spike_rate_hz", "seed"});
      if (!in.has("sensor") || !in.has("type")) throw ConfigError(in.where() + " needs a sensor and a type");
      SensorFault s;
      s.name = name;
      s.table = static_cast<int>(std::clamp(in.integer("table", 1), -1L, 100000L));
      s.sensor = parse_fault_sensor(in.text("sensor", ""), in.where() + ".sensor");
      s.type = parse_fault_type(in.text("type", ""), in.where() + ".type");
      const std::string mode = in.text("mode", "hold");
      if (mode != "hold" && mode != "zero")
        throw ConfigError(in.where() + ".mode = \"" + mode + "\" must be \"hold\" or \"zero\"");
      if (in.has("mode") && s.type != FaultType::kDropout)
        throw ConfigError(in.where() + ".mode is for a dropout, not a " + std::string(to_string(s.type)) + " fault");
      if (s.type == FaultType::kStuck && !in.has("value"))
        throw ConfigError(in.where() + ".value is required for a stuck fault (the reading, in the sensor's SI unit)");
      s.zero = mode == "zero";
      s.onset_s = in.number("onset_s", 0.0);
      s.duration_s = in.number("duration_s", 0.0);
      s.value = in.number("value", 0.0);
      s.amplitude = in.number("amplitude", 0.0);
      s.rate = in.number("rate", 0.0);
      s.spike_rate_hz = in.number("spike_rate_hz", 0.0);
      const long seed = in.integer("seed", 1);
      if (seed < 0) throw ConfigError(in.where() + ".seed = " + std::to_string(seed) + " must be >= 0");
      s.seed = static_cast<std::uint64_t>(seed);
      o.faults.push_back(s);
    }
    return 0;
  });
  return o;
}

std::filesystem::path Config::drive_file() const {
  const std::string p = impl_->text("simulate.drive");
  return p.empty() ? std::filesystem::path() : std::filesystem::path(p);
}

Config::IterateSection Config::iterate_section() const {
  const Impl& c = *impl_;
  IterateSection s;
  auto pair = [&](const std::string& key, double* lo, double* hi) {
    const Value& v = c.get(key);
    auto number = [](const Value& x) { return x.kind == Value::Kind::kInt || x.kind == Value::Kind::kFloat; };
    if (v.items.size() != 2 || !number(v.items[0]) || !number(v.items[1]) || !(v.items[0].number > 0.0) ||
        !(v.items[1].number > v.items[0].number) || !std::isfinite(v.items[1].number))
      throw ConfigError(key + " = " + show(v) + " must be [lo, hi] in Hz with 0 < lo < hi");
    *lo = v.items[0].number;
    *hi = v.items[1].number;
  };
  auto positive = [&](const std::string& key) {
    const double v = c.number(key);
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(key + " = " + check::format_value(v) + " must be a finite number > 0");
    return v;
  };
  s.identification_level = positive("iterate.identification_level");
  s.identification_s = positive("iterate.identification_s");
  pair("iterate.identification_band_hz", &s.identification_lo_hz, &s.identification_hi_hz);
  s.segment_s = positive("iterate.segment_s");
  s.discard_s = c.number("iterate.discard_s");
  if (!(s.discard_s >= 0.0) || !(s.discard_s + s.segment_s <= s.identification_s))
    throw ConfigError("iterate.discard_s = " + check::format_value(s.discard_s) +
                      " must be >= 0 and leave a segment of the noise run (iterate.identification_s = " +
                      check::format_value(s.identification_s) + ")");
  const long seed = c.integer("iterate.seed");
  if (seed < 0) throw ConfigError("iterate.seed = " + std::to_string(seed) + " must be >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  s.sensor_noise = c.flag("iterate.sensor_noise");
  s.sensor_correction = c.flag("iterate.sensor_correction");
  const std::string mode = c.text("iterate.mode");
  if (mode != "full" && mode != "diagonal")
    throw ConfigError("iterate.mode = \"" + mode + "\" must be \"full\" or \"diagonal\"");
  s.diagonal = mode == "diagonal";
  s.beta = c.number("iterate.beta");
  const long iters = c.integer("iterate.max_iterations");
  if (iters < 1 || iters > 100)
    throw ConfigError("iterate.max_iterations = " + std::to_string(iters) + " must be 1 to 100");
  s.max_iterations = static_cast<int>(iters);
  s.target_nrms_pct = c.number("iterate.target_nrms_pct");
  s.divergence_growth = c.number("iterate.divergence_growth");
  pair("iterate.band_hz", &s.band_lo_hz, &s.band_hi_hz);
  s.regularization = c.number("iterate.regularization");
  s.coherence_min = c.number("iterate.coherence_min");
  s.max_condition = c.number("iterate.max_condition");
  s.online = c.text("iterate.online");
  const long passes = c.integer("iterate.online_passes");
  if (passes < 1 || passes > 20)
    throw ConfigError("iterate.online_passes = " + std::to_string(passes) + " must be 1 to 20");
  s.online_passes = static_cast<int>(passes);
  return s;
}

Config::TuneSection Config::tune_section() const {
  const Impl& c = *impl_;
  TuneSection s;
  auto numbers = [&](const std::string& key) {
    const Value& v = c.get(key);
    std::vector<double> out;
    for (const Value& x : v.items) {
      if ((x.kind != Value::Kind::kFloat && x.kind != Value::Kind::kInt) || !std::isfinite(x.number))
        throw ConfigError("config key '" + key + "' = " + show(v) + " must be a list of finite numbers");
      out.push_back(x.number);
    }
    return out;
  };
  s.parameters = c.string_list("tune.parameters");
  if (s.parameters.empty()) throw ConfigError("tune.parameters is empty: name at least one parameter to tune");
  s.lower = numbers("tune.lower");
  s.upper = numbers("tune.upper");
  s.initial = numbers("tune.initial");
  const std::size_t n = s.parameters.size();
  auto same_size = [&](const char* key, std::size_t size, bool may_be_empty) {
    if (size != n && !(may_be_empty && size == 0))
      throw ConfigError(std::string(key) + " has " + std::to_string(size) + " entries but tune.parameters has " +
                        std::to_string(n) + (may_be_empty ? " (or give none)" : ""));
  };
  same_size("tune.lower", s.lower.size(), false);
  same_size("tune.upper", s.upper.size(), false);
  same_size("tune.initial", s.initial.size(), true);
  for (std::size_t i = 0; i < n; ++i)
    if (!(s.lower[i] < s.upper[i]))
      throw ConfigError("tune bounds of " + s.parameters[i] + ": lower = " + check::format_value(s.lower[i]) +
                        " must be < upper = " + check::format_value(s.upper[i]));
  s.objectives = c.string_list("tune.objectives");
  s.weights = numbers("tune.weights");
  if (s.objectives.empty()) throw ConfigError("tune.objectives is empty: give flat, interaction, tracking or match");
  if (s.weights.size() != s.objectives.size())
    throw ConfigError("tune.weights has " + std::to_string(s.weights.size()) + " entries but tune.objectives has " +
                      std::to_string(s.objectives.size()));
  for (std::size_t i = 0; i < s.objectives.size(); ++i) {
    const std::string& o = s.objectives[i];
    if (o != "flat" && o != "interaction" && o != "tracking" && o != "match")
      throw ConfigError("tune.objectives: unknown objective '" + o + "'" +
                        did_you_mean(o, {"flat", "interaction", "tracking", "match"}) +
                        " (known: flat, interaction, tracking, match)");
    if (!(s.weights[i] >= 0.0))
      throw ConfigError("tune.weights: the weight of " + o + " = " + check::format_value(s.weights[i]) +
                        " must be >= 0");
  }
  const std::vector<double> band = numbers("tune.band_hz");
  if (band.size() != 2 || !(band[0] > 0.0) || !(band[1] > band[0]))
    throw ConfigError("tune.band_hz = " + show(c.get("tune.band_hz")) + " must be [lo, hi] in Hz with 0 < lo < hi");
  s.band_lo_hz = band[0];
  s.band_hi_hz = band[1];
  const long points = c.integer("tune.band_points");
  if (points < 2 || points > 100000)
    throw ConfigError("tune.band_points = " + std::to_string(points) + " must be 2 to 100000");
  s.band_points = static_cast<int>(points);
  s.tracking_weights = numbers("tune.tracking_weights");
  if (s.tracking_weights.size() != 3 || s.tracking_weights[0] < 0.0 || s.tracking_weights[1] < 0.0 ||
      s.tracking_weights[2] < 0.0)
    throw ConfigError("tune.tracking_weights = " + show(c.get("tune.tracking_weights")) +
                      " must be three weights >= 0 (J1 in ms, J2 in %, J3 in %)");
  s.records = c.string_list("tune.records");
  s.validation_records = c.string_list("tune.validation_records");
  s.validation_specimens = c.string_list("tune.validation_specimens");
  s.match_features = c.string_list("tune.match_features");
  s.match_targets = numbers("tune.match_targets");
  if (s.match_targets.size() != s.match_features.size())
    throw ConfigError("tune.match_targets has " + std::to_string(s.match_targets.size()) +
                      " entries but tune.match_features has " + std::to_string(s.match_features.size()));
  s.match_frequency_hz = c.number("tune.match_frequency_hz");
  if (!(s.match_frequency_hz >= 0.0) || !std::isfinite(s.match_frequency_hz))
    throw ConfigError("tune.match_frequency_hz = " + check::format_value(s.match_frequency_hz) +
                      " must be >= 0 (0: the lumped specimen's natural frequency)");
  s.max_bare_deviation_db = c.number("tune.max_bare_deviation_db");
  s.min_damping_ratio = c.number("tune.min_damping_ratio");
  s.min_gain_margin_db = c.number("tune.min_gain_margin_db");
  s.min_phase_margin_deg = c.number("tune.min_phase_margin_deg");
  s.max_peak_drive = c.number("tune.max_peak_drive");
  s.max_stroke_fraction = c.number("tune.max_stroke_fraction");
  for (const char* key : {"tune.min_damping_ratio", "tune.min_gain_margin_db", "tune.min_phase_margin_deg",
                          "tune.max_peak_drive", "tune.max_stroke_fraction", "tune.max_bare_deviation_db"})
    if (!std::isfinite(c.number(key))) throw ConfigError(std::string(key) + " must be a finite number (0: off)");
  if (s.min_damping_ratio >= 1.0)
    throw ConfigError("tune.min_damping_ratio = " + check::format_value(s.min_damping_ratio) + " must be < 1");
  if (s.min_phase_margin_deg >= 180.0)
    throw ConfigError("tune.min_phase_margin_deg = " + check::format_value(s.min_phase_margin_deg) + " must be < 180");
  s.algorithm = c.text("tune.algorithm");
  s.local_algorithm = c.text("tune.local_algorithm");
  const long evals = c.integer("tune.max_evaluations");
  if (evals < 1 || evals > 10000000)
    throw ConfigError("tune.max_evaluations = " + std::to_string(evals) +
                      " must be 1 to 10000000 (a budget of zero tunes nothing)");
  s.max_evaluations = static_cast<int>(evals);
  s.max_time_s = c.number("tune.max_time_s");
  if (!(s.max_time_s >= 0.0) || !std::isfinite(s.max_time_s))
    throw ConfigError("tune.max_time_s = " + check::format_value(s.max_time_s) + " must be >= 0 (0: no time budget)");
  s.rel_tol = c.number("tune.rel_tol");
  if (!(s.rel_tol > 0.0 && s.rel_tol < 1.0))
    throw ConfigError("tune.rel_tol = " + check::format_value(s.rel_tol) + " must be in (0, 1)");
  s.random_start = c.flag("tune.random_start");
  const long seed = c.integer("tune.seed");
  if (seed < 0) throw ConfigError("tune.seed = " + std::to_string(seed) + " must be >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  s.penalty_weight = c.number("tune.penalty_weight");
  if (!(s.penalty_weight >= 0.0) || !std::isfinite(s.penalty_weight))
    throw ConfigError("tune.penalty_weight = " + check::format_value(s.penalty_weight) + " must be >= 0");
  return s;
}

Config::IdentifySection Config::identify_section() const {
  const Impl& c = *impl_;
  IdentifySection s;
  s.data = c.text("identify.data");
  if (!s.data.empty()) s.data = as_given_or_shipped(s.data);
  s.format = c.text("identify.format");
  s.time_column = c.text("identify.time");
  s.sample_rate_hz = c.number("identify.sample_rate_hz");
  s.kind = c.text("identify.kind");
  s.domain = c.text("identify.domain");
  s.hold = c.text("identify.hold");
  s.input = c.text("identify.input");
  s.outputs = c.string_list("identify.outputs");
  s.fit = c.string_list("identify.fit");
  const Value& band = c.get("identify.band_hz");
  if (band.items.size() != 2 || band.items[0].kind == Value::Kind::kString ||
      band.items[1].kind == Value::Kind::kString || band.items[0].kind == Value::Kind::kBool ||
      band.items[1].kind == Value::Kind::kBool)
    throw ConfigError("identify.band_hz = " + show(band) + " must be [lo, hi] in Hz");
  s.band_lo_hz = band.items[0].number;
  s.band_hi_hz = band.items[1].number;
  s.segment_s = c.number("identify.segment_s");
  s.delay_s = c.number("identify.delay_s");
  s.max_delay_s = c.number("identify.max_delay_s");
  s.max_iterations = static_cast<int>(c.integer("identify.max_iterations"));
  s.modes = static_cast<int>(c.integer("identify.modes"));
  s.poles = static_cast<int>(c.integer("identify.poles"));
  auto positive = [](const char* key, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(std::string(key) + " = " + check::format_value(v) + " must be a finite number > 0");
  };
  positive("identify.segment_s", s.segment_s);
  positive("identify.max_delay_s", s.max_delay_s);
  if (!(s.band_lo_hz > 0.0 && s.band_hi_hz > s.band_lo_hz && std::isfinite(s.band_hi_hz)))
    throw ConfigError("identify.band_hz = [" + check::format_value(s.band_lo_hz) + ", " +
                      check::format_value(s.band_hi_hz) + "] must satisfy 0 < lo < hi");
  if (!(s.sample_rate_hz >= 0.0) || !std::isfinite(s.sample_rate_hz))
    throw ConfigError("identify.sample_rate_hz = " + check::format_value(s.sample_rate_hz) + " must be >= 0");
  if (!(s.delay_s >= 0.0 && s.delay_s < 1.0))
    throw ConfigError("identify.delay_s = " + check::format_value(s.delay_s) + " must be in [0, 1) s");
  if (s.max_iterations < 1 || s.max_iterations > 10000)
    throw ConfigError("identify.max_iterations = " + std::to_string(s.max_iterations) + " must be 1 to 10000");
  std::map<std::string, IdentifySection::Channel> channels;
  for (const auto& kv : c.values) {
    // (Not a structured binding: clang 14 cannot capture one in the lambda below.)
    const std::string& k = kv.first;
    const Value& v = kv.second;
    if (k.rfind("identify.channels.", 0) != 0) continue;
    const std::string rest = k.substr(18);
    const std::size_t dot = rest.find('.');
    if (dot == std::string::npos || dot == 0 || rest.find('.', dot + 1) != std::string::npos)
      throw ConfigError("config key '" + k + "' (" + v.origin +
                        "): a channel is [identify.channels.NAME] with column, role, unit, scale");
    const std::string name = rest.substr(0, dot), field = rest.substr(dot + 1);
    IdentifySection::Channel& ch = channels[name];
    ch.name = name;
    auto want = [&](Value::Kind kind) {
      const bool ok = v.kind == kind || (kind == Value::Kind::kFloat && v.kind == Value::Kind::kInt);
      if (!ok)
        throw ConfigError("config key '" + k + "' = " + show(v) + " (" + v.origin + ") must be " + kind_name(kind));
    };
    if (field == "column") {
      if (v.kind == Value::Kind::kInt) {
        ch.column = std::to_string(static_cast<long>(v.number));
      } else {
        want(Value::Kind::kString);
        ch.column = v.text;
      }
    } else if (field == "role") {
      want(Value::Kind::kString);
      ch.role = v.text;
    } else if (field == "unit") {
      want(Value::Kind::kString);
      ch.unit = v.text;
    } else if (field == "scale") {
      want(Value::Kind::kFloat);
      ch.scale = v.number;
    } else {
      throw ConfigError("config key '" + k + "' (" + v.origin + "): unknown channel field '" + field +
                        "' (known: column, role, unit, scale)");
    }
  }
  for (auto& [name, ch] : channels) {
    if (ch.column.empty()) ch.column = name;
    if (ch.role.empty())
      throw ConfigError("identify.channels." + name +
                        ".role is required (drive, displacement, acceleration, delta_p, force, reference)");
    s.channels.push_back(ch);
  }
  return s;
}

std::optional<Config::PlantChange> Config::plant_change() const {
  const double at = impl_->number("simulate.change_at_s");
  const std::vector<std::string> list = impl_->string_list("simulate.change");
  if (!std::isfinite(at)) throw ConfigError("simulate.change_at_s = " + check::format_value(at) + " must be finite");
  if (at < 0.0) {
    if (!list.empty())
      throw ConfigError("simulate.change is set but simulate.change_at_s = " + check::format_value(at) +
                        " (< 0: no change); give the time of the change");
    return std::nullopt;
  }
  if (list.empty())
    throw ConfigError("simulate.change_at_s = " + check::format_value(at) +
                      " but simulate.change is empty; give the plant's new values, e.g. "
                      "[\"table.bulk_modulus_pa=4.9e8\"]");
  return plant_change(at, list);
}

Config::PlantChange Config::plant_change(double at, const std::vector<std::string>& list) const {
  if (!(at >= 0.0) || !std::isfinite(at))
    throw ConfigError("simulate.change_at_s = " + check::format_value(at) + " must be finite and >= 0 for a change");
  PlantChange change;
  change.at_s = at;
  change.assignments = list;
  Config after(*this);
  for (const std::string& a : list) {
    if (!is_model_key(a.substr(0, a.find('='))))
      throw ConfigError("simulate.change: '" + a +
                        "' does not change the plant (the keys of [table], [valve], [sensor] and [specimen] do)");
    try {
      after.set(a);
    } catch (const ConfigError& e) {
      throw ConfigError("simulate.change: " + std::string(e.what()));
    }
  }
  try {
    change.after = after.model();
  } catch (const ConfigError& e) {
    throw ConfigError("simulate.change: " + std::string(e.what()));
  }
  return change;
}

Config::CompensatorSpec Config::compensator_spec() const {
  CompensatorSpec spec;
  spec.name = impl_->text("compensator.name");
  for (const auto& [k, v] : impl_->values) {
    if (k.rfind("compensator.", 0) != 0 || k == "compensator.name") continue;
    const std::string name = k.substr(12);
    switch (v.kind) {
      case Value::Kind::kBool:
        spec.params[name] = v.flag;
        break;
      case Value::Kind::kInt:
      case Value::Kind::kFloat:
        spec.params[name] = v.number;
        break;
      case Value::Kind::kString:
        spec.params[name] = v.text;
        break;
      case Value::Kind::kArray:
        break;
    }
  }
  if (spec.name == "none" && !spec.params.empty())
    throw ConfigError("config key 'compensator." + spec.params.begin()->first +
                      "' is set but compensator.name = \"none\"");
  return spec;
}

std::vector<std::string> Config::measured_signals() const {
  const std::vector<std::string> m = impl_->string_list("sensors.measured");
  static const std::vector<std::string> known{"displacement", "velocity", "acceleration", "delta_p", "force"};
  for (const auto& s : m)
    if (std::find(known.begin(), known.end(), s) == known.end())
      throw ConfigError("sensors.measured: unknown signal \"" + s +
                        "\" (known: displacement, velocity, acceleration, delta_p, force)");
  for (const char* need : {"displacement", "velocity", "acceleration"})
    if (std::find(m.begin(), m.end(), need) == m.end())
      throw ConfigError(std::string("sensors.measured must include \"") + need + "\": three-variable control needs it");
  return m;
}

Config::OutputOptions Config::simulation_output() const {
  const Impl& c = *impl_;
  OutputOptions o;
  o.band_lo_hz = c.number("simulate.metrics_band_lo_hz");
  o.band_hi_hz = c.number("simulate.metrics_band_hi_hz");
  if (!(o.band_lo_hz >= 0.0) || !std::isfinite(o.band_lo_hz))
    throw ConfigError("simulate.metrics_band_lo_hz = " + check::format_value(o.band_lo_hz) + " must be >= 0");
  if (!(o.band_hi_hz > o.band_lo_hz) || !std::isfinite(o.band_hi_hz))
    throw ConfigError("simulate.metrics_band_hi_hz = " + check::format_value(o.band_hi_hz) +
                      " must be > simulate.metrics_band_lo_hz = " + check::format_value(o.band_lo_hz));
  const long d = c.integer("simulate.log_decimation");
  if (d < 1 || d > 4096) throw ConfigError("simulate.log_decimation = " + std::to_string(d) + " must be in [1, 4096]");
  o.log_decimation = static_cast<int>(d);
  return o;
}

nlohmann::json to_json(const ModelParams& p) {
  using nlohmann::json;
  json tables = json::array();
  for (const TableParams& t : p.tables) {
    tables.push_back({
        {"mass_kg", t.mass_kg},
        {"piston_area_m2", t.piston_area_m2},
        {"oil_volume_m3", t.oil_volume_m3},
        {"bulk_modulus_pa", t.bulk_modulus_pa},
        {"flow_pressure_coefficient_m5_per_n_s", t.flow_pressure_coefficient_m5_per_n_s},
        {"leakage_coefficient_m5_per_n_s", t.leakage_coefficient_m5_per_n_s},
        {"flow_gain_m3_per_s", t.flow_gain_m3_per_s},
        {"stroke_m", t.stroke_m},
        {"valve", {{"natural_frequency_hz", t.valve.natural_frequency_hz}, {"damping_ratio", t.valve.damping_ratio}}},
        {"sensor",
         {{"natural_frequency_hz", t.sensor.natural_frequency_hz}, {"damping_ratio", t.sensor.damping_ratio}}},
        {"derived",
         {{"total_flow_pressure_coefficient_m5_per_n_s", t.total_flow_pressure_coefficient()},
          {"oil_column_frequency_hz", t.oil_column_frequency_rad_s() / (2.0 * 3.14159265358979323846)},
          {"hydraulic_damping_ratio", t.total_flow_pressure_coefficient() / t.piston_area_m2 *
                                          std::sqrt(t.bulk_modulus_pa * t.mass_kg / t.oil_volume_m3)}}},
    });
  }
  auto matrix = [](const Eigen::MatrixXd& m) {
    json rows = json::array();
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      json r = json::array();
      for (Eigen::Index j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
      rows.push_back(r);
    }
    return rows;
  };
  const Specimen& s = p.specimen;
  json spec = {
      {"model", p.lumped ? "lumped" : (s.empty() ? "none" : "matrices")},
      {"dofs", s.dof_names},
      {"attachment_names", s.attachment_names},
      {"attachment_tables", json::array()},
      {"mass_matrix_kg", matrix(s.mass_kg)},
      {"stiffness_matrix_n_per_m", matrix(s.stiffness_n_per_m)},
      {"damping_matrix_n_s_per_m", matrix(s.damping_n_s_per_m)},
  };
  for (int t : s.attachment_tables) spec["attachment_tables"].push_back("table" + std::to_string(t + 1));
  if (p.lumped) {
    const LumpedSpecimen& l = *p.lumped;
    spec["mass_kg"] = l.mass_kg;
    spec["natural_frequency_hz"] = l.natural_frequency_hz;
    spec["damping_ratio"] = l.damping_ratio;
    spec["convention"] =
        "f_p and zeta_p of the specimen mode with the tables held still: (2 pi f_p)^2 = n_a k / M_p, c = 2 zeta_p "
        "sqrt(k M_p / n_a)";
    spec["derived"] = {{"stiffness_n_per_m", l.stiffness_n_per_m()}, {"damping_n_s_per_m", l.damping_n_s_per_m()}};
  }
  return {
      {"units", "SI"},
      {"array", {{"tables", p.n_tables()}}},
      {"tables", tables},
      {"specimen", spec},
      {"tvc",
       {{"ka_ref_s2_per_m", p.tvc.ka_ref_s2_per_m},
        {"kv_ref_s_per_m", p.tvc.kv_ref_s_per_m},
        {"kd_ref_per_m", p.tvc.kd_ref_per_m},
        {"ka_fb_s2_per_m", p.tvc.ka_fb_s2_per_m},
        {"kv_fb_s_per_m", p.tvc.kv_fb_s_per_m},
        {"kd_fb_per_m", p.tvc.kd_fb_per_m}}},
  };
}

nlohmann::json Config::resolved_json() const {
  nlohmann::json j = to_json(model());
  const FrequencyGrid g = frequency_grid();
  j["freq"] = {{"f_min_hz", g.f_min_hz}, {"f_max_hz", g.f_max_hz}, {"points", g.points}};
  nlohmann::json sim = nlohmann::json::object();
  for (const auto& [k, v] : impl_->values)
    if (k.rfind("simulate.", 0) == 0) {
      const std::string name = k.substr(9);
      switch (v.kind) {
        case Value::Kind::kBool:
          sim[name] = v.flag;
          break;
        case Value::Kind::kInt:
          sim[name] = static_cast<long>(v.number);
          break;
        case Value::Kind::kFloat:
          sim[name] = v.number;
          break;
        case Value::Kind::kString:
          sim[name] = v.text;
          break;
        case Value::Kind::kArray:
          sim[name] = show(v);
          break;
      }
    }
  sim["record_resolved_path"] = record_spec().path.string();
  j["simulate"] = sim;
  {
    const SafetyOptions so = safety_options();
    nlohmann::json saf = nlohmann::json::object();
    for (const auto& [k, v] : impl_->values)
      if (k.rfind("safety.", 0) == 0) {
        if (v.kind == Value::Kind::kBool)
          saf[k.substr(7)] = v.flag;
        else
          saf[k.substr(7)] = v.number;
      }
    nlohmann::json il = nlohmann::json::array(), fl = nlohmann::json::array();
    for (const InterlockLimit& l : so.interlocks)
      il.push_back({{"name", l.name},
                    {"signal", std::string(to_string(l.signal))},
                    {"limit", l.limit},
                    {"unit", std::string(unit_of(l.signal))},
                    {"action", std::string(to_string(l.action))},
                    {"table", l.table}});
    for (const SensorFault& f : so.faults)
      fl.push_back({{"name", f.name},
                    {"table", f.table},
                    {"sensor", std::string(sensor_name(f.sensor))},
                    {"type", std::string(to_string(f.type))},
                    {"mode", f.zero ? "zero" : "hold"},
                    {"onset_s", f.onset_s},
                    {"duration_s", f.duration_s},
                    {"value", f.value},
                    {"amplitude", f.amplitude},
                    {"rate", f.rate},
                    {"spike_rate_hz", f.spike_rate_hz},
                    {"seed", f.seed}});
    saf["interlocks"] = il;
    saf["faults"] = fl;
    j["safety"] = saf;
  }
  j["sensors"] = {{"measured", measured_signals()},
                  {"compensator_acceleration_error", impl_->number("sensors.compensator_acceleration_error")},
                  {"compensator_force_error", impl_->number("sensors.compensator_force_error")}};
  const CompensatorSpec comp = compensator_spec();
  nlohmann::json cj = {{"name", comp.name}};
  for (const auto& kv : comp.params) std::visit([&](const auto& x) { cj[kv.first] = x; }, kv.second);
  j["compensator"] = cj;
  nlohmann::json origins = nlohmann::json::object();
  for (const auto& [k, v] : impl_->values)
    if (v.origin.rfind("built-in default", 0) != 0) origins[k] = v.origin;
  j["set_by_user"] = origins;
  return j;
}

}  // namespace shakearray
