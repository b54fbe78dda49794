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

// The modal specimen (core/specimen.hpp, specimen.model = "modal") with every identifiable
// mode: frequencies, damping ratios, the fitted residues at the measured points, and the
// effective masses as fractions of the configured total. Accelerations give no mass: the
// fraction of mode m is sum_j r_jm / n over the n measured points, exact when the points
// carry the whole mass in equal parts (r_jm = phi_jm Gamma_m, and then M_eff,m / M =
// sum_j r_jm / n); said in the file. A mode that is not identifiable stays a comment.
std::string modal_fragment(const FitResult& f) {
  if (f.modes.empty()) return "";
  std::ostringstream o;
  const std::size_t n = f.outputs.size();
  const auto fraction = [&](const Mode& m) {
    double sum = 0.0;
    for (double r : m.residues) sum += r;
    return sum / static_cast<double>(std::max<std::size_t>(1, n));
  };
  std::vector<const Mode*> kept;
  double total = 0.0;
  for (std::size_t i = 0; i < f.modes.size(); ++i) {
    const Mode& m = f.modes[i];
    const char* why = !m.identifiable ? "not identifiable from these data"
                      : !(fraction(m) > 0.0) ? "its effective mass from these points is not positive"
                                             : nullptr;
    if (why) {
      o << "# mode " << i + 1 << ": " << g(m.frequency_hz) << " Hz, damping ratio " << g(m.damping_ratio) << " ("
        << why << ": left out)\n";
      continue;
    }
    kept.push_back(&m);
    total += fraction(m);
  }
  // Fit noise can take the fractions of all modes a little past one; they cannot exceed it.
  const double scale = total > 1.0 ? 1.0 / total : 1.0;
  if (total > 1.0) o << "# The fitted mass fractions summed to " << g(total) << "; scaled to sum to 1.\n";
  if (kept.empty()) {
    o << "# No mode is identifiable from these data: no specimen is written.\n";
    return o.str();
  }
  auto list = [&](auto value) {
    std::string t = "[";
    for (std::size_t k = 0; k < kept.size(); ++k) t += (k ? ", " : "") + toml_number(value(*kept[k]));
    return t + "]";
  };
  o << "# The specimen as its " << kept.size() << " identified mode(s) on table 1 (parallel oscillators, core/specimen.hpp).\n"
    << "# Effective masses: fractions sum_j r_jm / " << n
    << " of total_mass_kg, exact when the measured points carry the whole mass in equal parts.\n";
  if (f.specimen_total_mass_kg > 0.0)
    o << "# total_mass_kg is the configured specimen's mass; set the specimen's own if it differs.\n";
  else
    o << "# No specimen mass was configured: set total_mass_kg to the specimen's mass before using this file.\n";
  o << "\n[specimen]\nmodel = \"modal\"\nattached_to = [\"table1\"]\n"
    << (f.specimen_total_mass_kg > 0.0 ? "" : "# ") << "total_mass_kg = "
    << toml_number(f.specimen_total_mass_kg > 0.0 ? f.specimen_total_mass_kg : 1.0) << "\n"
    << "modal_frequencies_hz = " << list([](const Mode& m) { return m.frequency_hz; }) << "\n"
    << "modal_damping_ratios = " << list([](const Mode& m) { return m.damping_ratio; }) << "\n"
    << "modal_mass_fractions = " << list([&](const Mode& m) { return scale * fraction(m); }) << "\n"
    << "outputs = [";
  for (std::size_t j = 0; j < n; ++j) o << (j ? ", " : "") << "\"" << f.outputs[j].channel << "\"";
  o << "]\nmodal_residues = [";
  for (std::size_t j = 0; j < n; ++j) {
    o << (j ? ", " : "") << "[";
    for (std::size_t k = 0; k < kept.size(); ++k) o << (k ? ", " : "") << toml_number(kept[k]->residues.at(j));
    o << "]";
  }
  o << "]\n";
  return o.str();
}

// Why a transfer fit cannot be a table's model, or "" when it can: its input and output
// the same quantity (displacement to displacement, or acceleration to acceleration: the
// same transfer), at least two poles (a table's displacement falls as 1/s^2 at least), and
// the gain and poles identifiable.
std::string transfer_not_a_plant(const FitResult& f) {
  if (!f.transfer) return "no transfer was fitted";
  const std::string out = f.outputs.empty() ? std::string() : f.outputs.front().unit;
  if (f.input_unit.empty() || out != f.input_unit || (out != "m" && out != "m/s^2"))
    return "its input (" + f.input + ", " + (f.input_unit.empty() ? std::string("?") : f.input_unit) + ") and output (" +
           (f.outputs.empty() ? std::string("?") : f.outputs.front().channel) + ", " + out +
           ") are not both displacements or both accelerations of the table";
  int order = 0;
  for (const FitParameter& p : f.parameters) {
    if (p.name.rfind("pole_pair", 0) == 0 && p.name.find("frequency") != std::string::npos) order += 2;
    if (p.name == "real_pole.frequency_hz") order += 1;
  }
  if (order < 2)
    return "it has " + std::to_string(order) + " pole(s), and a table's displacement must fall at least as 1/s^2 "
           "(set identify.poles >= 2)";
  for (const FitParameter& p : f.parameters)
    if (p.name != "delay_s" && !p.identifiable) return p.name + " is not identifiable (" + p.note + ")";
  return "";
}

// table.model = "transfer" with the fitted gain, poles and delay; or, for a fit that cannot
// be a table, comments that say why.
std::string transfer_fragment(const FitResult& f) {
  if (!f.transfer) return "";
  const TransferSummary& t = *f.transfer;
  std::ostringstream o;
  const std::string why = transfer_not_a_plant(f);
  const std::string c = why.empty() ? "" : "# ";
  if (!why.empty())
    o << "# This transfer cannot be a table's model: " << why << ". The fit, for reference:\n";
  else
    o << "# The table as its fitted tracking, " << f.input << " -> " << f.outputs.front().channel
      << " (table.model = \"transfer\", core/lti_table.hpp); every table of the array takes it.\n";
  o << "# gain = " << g(t.gain) << ", bandwidth (-3 dB) = " << g(t.bandwidth_hz) << " Hz, delay = " << g(t.delay_s)
    << " s\n\n";
  const FitParameter* d = find_parameter(f, "delay_s");
  o << c << "[table]\n" << c << "model = \"transfer\"\n";
  if (d && d->identifiable)
    o << c << "delay_s = " << toml_number(std::max(0.0, t.delay_s)) << "\n";
  else
    o << "# delay_s = " << toml_number(t.delay_s) << "   (not identifiable" << (d ? ": " + d->note : std::string()) << ")\n";
  o << "\n" << c << "[table.transfer]\n" << c << "gain = " << toml_number(t.gain) << "\n";
  std::string pairs, reals;
  for (const FitParameter& p : f.parameters) {
    const std::string& n = p.name;
    if (n.rfind("pole_pair", 0) == 0 && n.find(".frequency_hz") != std::string::npos) {
      const FitParameter* z = find_parameter(f, n.substr(0, n.find('.')) + ".damping_ratio");
      pairs += std::string(pairs.empty() ? "" : ", ") + "[" + toml_number(p.value) + ", " +
               toml_number(z ? z->value : 1.0) + "]";
    }
    if (n == "real_pole.frequency_hz") reals += std::string(reals.empty() ? "" : ", ") + toml_number(p.value);
  }
  o << c << "pole_pairs = [" << pairs << "]\n" << c << "real_poles_hz = [" << reals << "]\n";
  return o.str();
}

// The fit at its configured order, or (order = "auto") at the order the data support, the
// order set through `order` before each fit.
FitResult at_order(const IdentifyOptions& o, int* order, const std::function<FitResult()>& fit) {
  if (o.order != "auto") return fit();
  return choose_order(
      [&](int k) {
        *order = k;
        return fit();
      },
      o.max_order, o.order_criterion);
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
        FitResult r = at_order(*ctx.options, &spec.modes, [&] { return fit_modal(record, spec); });
        const Specimen& sp = ctx.model->specimen;
        double mass = sp.mass_kg.size() > 0 ? sp.mass_kg.trace() : 0.0;
        for (double m : sp.boundary_mass_kg) mass += m;
        r.specimen_total_mass_kg = mass;
        return r;
      },
      modal_fragment);
  add("transfer", "gain, poles and a pure delay from any channel to any channel",
      [](const LabRecord& record, const FitContext& ctx) {
        TransferSpec spec;
        spec.common = ctx.common;
        spec.poles = ctx.options->poles;
        spec.max_delay_s = ctx.options->max_delay_s;
        FitResult r = at_order(*ctx.options, &spec.poles, [&] { return fit_transfer(record, spec); });
        if (const std::string why = transfer_not_a_plant(r); !why.empty())
          r.warnings.push_back("fit.toml holds no table model: this transfer cannot be a table's model (" + why + ")");
        return r;
      },
      transfer_fragment);
}

}  // namespace shakearray::identify
