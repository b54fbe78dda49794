// An identification kind of a user's own, as identify/kinds.hpp says to add one: this one
// file and one registration call (register_static_gain_kind, in test_identify_kind.cpp).
// It fits y = K u (+ b when [identify.static_gain] offset = true) by linear least squares,
// with the standard error of K from the residual variance, and writes K into fit.toml as a
// comment (no configuration key holds a static gain).
#include "static_gain_kind.hpp"

#include <cmath>

namespace shakearray {
namespace {

struct StaticGainOptions {
  bool offset = false;
  static const ParamTable<StaticGainOptions>& table() {
    static const ParamTable<StaticGainOptions> t{
        flag("offset", &StaticGainOptions::offset, "fit a constant offset beside the gain"),
    };
    return t;
  }
};

identify::FitResult fit_static_gain(const identify::LabRecord& record, const identify::FitContext& ctx) {
  const StaticGainOptions o =
      read_params(StaticGainOptions::table(), ctx.own, "identification kind 'static_gain'", "identify.static_gain");
  const std::vector<double>& u = record.channel(ctx.common.input).si;
  identify::FitResult f;
  f.kind = "static_gain";
  f.domain = "time";
  f.hold = "none";
  f.input = ctx.common.input;
  f.fs_hz = record.fs_hz;
  f.samples = record.samples;
  f.band_lo_hz = ctx.common.band_lo_hz;
  f.band_hi_hz = ctx.common.band_hi_hz;
  const auto n = static_cast<double>(u.size());
  double mu = 0.0;
  if (o.offset)
    for (double x : u) mu += x / n;
  for (const std::string& name : ctx.common.outputs) {
    const identify::LabChannel& ch = record.channel(name);
    double my = 0.0;
    if (o.offset)
      for (double y : ch.si) my += y / n;
    double suu = 0.0, suy = 0.0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      suu += (u[k] - mu) * (u[k] - mu);
      suy += (u[k] - mu) * (ch.si[k] - my);
    }
    const double gain = suy / suu, b = my - gain * mu;
    identify::OutputComparison c;
    c.channel = name;
    c.unit = ch.unit;
    double sse = 0.0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      c.measured.push_back(ch.si[k]);
      c.model.push_back(gain * u[k] + b);
      sse += (ch.si[k] - c.model.back()) * (ch.si[k] - c.model.back());
    }
    c.fit_percent = identify::fit_percent(c.measured, c.model);
    const double dof = n - (o.offset ? 2.0 : 1.0);
    f.parameters.push_back({"gain_" + name, "1", gain, std::sqrt(sse / dof / suu), true, ""});
    if (o.offset) f.parameters.push_back({"offset_" + name, ch.unit, b, std::sqrt(sse / dof / n), true, ""});
    f.solve.residuals += u.size();
    f.solve.residual_variance = sse / dof;
    f.outputs.push_back(std::move(c));
  }
  f.solve.converged = true;
  f.solve.termination = "closed form (linear least squares)";
  f.started_from = "closed form";
  return f;
}

std::string static_gain_fragment(const identify::FitResult& f) {
  std::string s = "# static gains (no configuration key holds one):\n";
  for (const identify::FitParameter& p : f.parameters) s += "# " + p.name + " = " + identify::toml_number(p.value) + "\n";
  return s;
}

}  // namespace

void register_static_gain_kind(identify::KindRegistry& registry) {
  identify::IdentifyKind k;
  k.name = "static_gain";
  k.summary = "the least-squares gain from the input to each output";
  k.options = param_specs(StaticGainOptions::table());
  k.fit = fit_static_gain;
  k.model_fragment = static_gain_fragment;
  registry.add(std::move(k));
}

}  // namespace shakearray
