// Config::safety_options: [safety], [interlock.NAME] and [fault.NAME] (safety.hpp).
#include <algorithm>

#include "shakearray/core/config.hpp"
#include "shakearray/core/config_store.hpp"
#include "shakearray/core/safety.hpp"

namespace shakearray {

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
  c.read_fields("safety", o);
  c.read_fields("safety", o.fallback);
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

}  // namespace shakearray
