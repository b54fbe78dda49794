#include "shakearray/identify/kinds.hpp"

#include <sstream>
#include <stdexcept>

#include "shakearray/core/suggest.hpp"

namespace shakearray::identify {

void KindRegistry::add(IdentifyKind kind) {
  if (kind.name.empty()) throw std::invalid_argument("an identification kind needs a name");
  if (!kind.fit) throw std::invalid_argument("identification kind '" + kind.name + "' has no fit()");
  const std::lock_guard<std::mutex> lock(mutex_);
  for (const IdentifyKind& k : kinds_)
    if (k.name == kind.name) throw std::invalid_argument("identification kind '" + kind.name + "' is registered twice");
  kinds_.push_back(std::move(kind));
}

const IdentifyKind& KindRegistry::at(const std::string& name) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> known;
  for (const IdentifyKind& k : kinds_) {
    if (k.name == name) return k;
    known.push_back(k.name);
  }
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  throw std::invalid_argument("identify.kind '" + name + "' is not one of " + list + did_you_mean(name, known) +
                              " (a program of your own adds a kind with identify::kinds().add)");
}

std::vector<std::string> KindRegistry::names() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const IdentifyKind& k : kinds_) out.push_back(k.name);
  return out;
}

KindRegistry& kinds() {
  static KindRegistry registry;
  static const bool registered = (register_builtin_kinds(registry), true);
  (void)registered;
  return registry;
}

std::string toml_number(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  std::string s = o.str();
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

namespace {

std::string g(double v, int digits = 6) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

const FitParameter* find_parameter(const FitResult& f, const std::string& name) {
  for (const FitParameter& p : f.parameters)
    if (p.name == name) return &p;
  return nullptr;
}

// [table], [valve] and [sensor] keys of the fitted parameters; one the data could not pin
// down stays a comment, with why.
std::string hydraulic_fragment(const FitResult& f) {
  if (!f.table) return "";
  const TableParams& t = *f.table;
  auto line = [&](const char* parameter, const std::string& key, double value, const std::string& note) {
    const FitParameter* p = find_parameter(f, parameter);
    if (!p) return std::string();
    std::string text = key + " = " + toml_number(value);
    if (!note.empty()) text += "  # " + note;
    if (!p->identifiable) return "# " + text + "   (not identifiable: " + p->note + ")\n";
    return text + "\n";
  };
  const std::string table =
      line("mass_kg", "mass_kg", t.mass_kg, "") +
      line("oil_stiffness_pa_per_m3", "bulk_modulus_pa", t.bulk_modulus_pa,
           "beta/V fitted, times oil_volume_m3 = " + toml_number(t.oil_volume_m3)) +
      line("kce_m5_per_n_s", "flow_pressure_coefficient_m5_per_n_s", t.flow_pressure_coefficient_m5_per_n_s,
           "K_ce fitted, less leakage_coefficient_m5_per_n_s") +
      line("kce_m5_per_n_s", "leakage_coefficient_m5_per_n_s", t.leakage_coefficient_m5_per_n_s, "") +
      line("flow_gain_m3_per_s", "flow_gain_m3_per_s", t.flow_gain_m3_per_s, "");
  const std::string valve = line("valve_hz", "natural_frequency_hz", t.valve.natural_frequency_hz, "") +
                            line("valve_zeta", "damping_ratio", t.valve.damping_ratio, "");
  const std::string sensor = line("sensor_hz", "natural_frequency_hz", t.sensor.natural_frequency_hz, "") +
                             line("sensor_zeta", "damping_ratio", t.sensor.damping_ratio, "");
  std::ostringstream o;
  o << "# Every table of the array takes these values.\n";
  if (!table.empty()) o << "\n[table]\n" << table;
  if (!valve.empty()) o << "\n[valve]\n" << valve;
  if (!sensor.empty()) o << "\n[sensor]\n" << sensor;
  if (const FitParameter* d = find_parameter(f, "delay_s"))
    o << "\n# delay_s = " << toml_number(d->value)
      << " s between the drive record and the valve: not a configuration key (simulate.delay_samples counts the "
         "loop's own whole samples)\n";
  return o.str();
}

// [specimen] natural_frequency_hz and damping_ratio of the lowest mode, for the lumped
// specimen (its mass stays as configured: accelerations alone do not give it); the other
// modes as comments.
std::string modal_fragment(const FitResult& f) {
  if (f.modes.empty()) return "";
  const Mode& m = f.modes.front();
  std::ostringstream o;
  o << "# The lowest mode as the lumped specimen's (its mass stays as configured).\n";
  const std::string prefix = m.identifiable ? "" : "# ";
  if (!m.identifiable) o << "# The lowest mode is not identifiable from these data: not applied.\n";
  o << "\n"
    << prefix << "[specimen]\n"
    << prefix << "natural_frequency_hz = " << toml_number(m.frequency_hz) << "\n"
    << prefix << "damping_ratio = " << toml_number(m.damping_ratio) << "\n";
  for (std::size_t i = 1; i < f.modes.size(); ++i)
    o << "# mode " << i + 1 << ": " << g(f.modes[i].frequency_hz) << " Hz, damping ratio "
      << g(f.modes[i].damping_ratio) << "\n";
  return o.str();
}

// Comments only: no configuration key holds a transfer function.
std::string transfer_fragment(const FitResult& f) {
  if (!f.transfer) return "";
  const TransferSummary& t = *f.transfer;
  std::ostringstream o;
  o << "# No configuration key holds a transfer function; the fit, for reference:\n"
    << "# gain = " << g(t.gain) << ", bandwidth (-3 dB) = " << g(t.bandwidth_hz) << " Hz, delay = " << g(t.delay_s)
    << " s\n";
  for (const auto& p : t.poles) o << "# pole: " << g(p.frequency_hz) << " Hz, damping ratio " << g(p.damping_ratio) << "\n";
  return o.str();
}

}  // namespace

void register_builtin_kinds(KindRegistry& registry) {
  const auto add = [&](const char* name, const char* summary, auto fit,
                       std::function<std::string(const FitResult&)> fragment) {
    IdentifyKind k;
    k.name = name;
    k.summary = summary;
    k.fit = fit;
    k.model_fragment = std::move(fragment);
    registry.add(std::move(k));
  };
  add("hydraulic", "one table's own model (paper eqs. 1-3, servo-valve, sensors) from the drive",
      [](const LabRecord& record, const FitContext& ctx) {
        HydraulicSpec spec;
        spec.common = ctx.common;
        spec.start = ctx.model->tables.at(0);
        spec.fit = ctx.options->fit;
        spec.delay_start_s = ctx.options->delay_s;
        return fit_hydraulic(record, spec);
      },
      hydraulic_fragment);
  add("specimen_modal", "a classically damped specimen's modes from its base acceleration",
      [](const LabRecord& record, const FitContext& ctx) {
        ModalSpec spec;
        spec.common = ctx.common;
        spec.modes = ctx.options->modes;
        return fit_modal(record, spec);
      },
      modal_fragment);
  add("transfer", "gain, poles and a pure delay from any channel to any channel (frequency domain)",
      [](const LabRecord& record, const FitContext& ctx) {
        TransferSpec spec;
        spec.common = ctx.common;
        spec.poles = ctx.options->poles;
        spec.max_delay_s = ctx.options->max_delay_s;
        return fit_transfer(record, spec);
      },
      transfer_fragment);
}

}  // namespace shakearray::identify
