#include "shakearray/identify/fit_shared.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "shakearray/core/signal.hpp"

namespace shakearray::identify {
namespace {
std::string num(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}
}  // namespace

Domain parse_domain(const std::string& text) {
  if (text == "time") return Domain::kTime;
  if (text == "frequency") return Domain::kFrequency;
  throw LabDataError("identify.domain '" + text + "' is not time or frequency");
}

Hold parse_hold(const std::string& text) {
  if (text == "zoh") return Hold::kZoh;
  if (text == "foh") return Hold::kFoh;
  throw LabDataError("identify.hold '" + text + "' is not zoh or foh");
}

FitResult begin_result(const std::string& kind, const LabRecord& rec, const FitCommon& c) {
  FitResult r;
  r.kind = kind;
  r.domain = c.domain == Domain::kTime ? "time" : "frequency";
  r.hold = c.hold == Hold::kZoh ? "zoh" : "foh";
  r.input = c.input;
  r.fs_hz = rec.fs_hz;
  r.samples = rec.samples;
  r.band_lo_hz = c.band_lo_hz;
  r.band_hi_hz = c.band_hi_hz;
  if (rec.jitter_worst > 0.01)
    r.warnings.push_back("the time step jitters by up to " + num(100.0 * rec.jitter_worst) +
                         " % (RMS " + num(100.0 * rec.jitter_rms) + " %); the fit treats the record as uniform");
  return r;
}

Signals select_signals(const LabRecord& rec, const FitCommon& c, const std::vector<Role>& input_roles,
                       const std::vector<Role>& output_roles, const std::string& why) {
  if (!(c.band_lo_hz > 0.0 && c.band_hi_hz > c.band_lo_hz))
    throw LabDataError("identify.band_hz [" + num(c.band_lo_hz) + ", " + num(c.band_hi_hz) + "] must be 0 < lo < hi");
  if (c.band_hi_hz >= 0.5 * rec.fs_hz)
    throw LabDataError("identify.band_hz reaches " + num(c.band_hi_hz) + " Hz, at or above the record's Nyquist frequency " +
                       num(0.5 * rec.fs_hz) + " Hz");
  Signals s;
  if (c.input.empty()) throw LabDataError("identify.input: no input channel named");
  s.input = &rec.channel(c.input);
  if (!c.reference.empty()) {
    const LabChannel& r = rec.channel(c.reference);
    if (&r == s.input) throw LabDataError("identify.reference '" + c.reference + "' is the input itself");
    if (!(c.projection_s > 0.0)) throw LabDataError("identify.projection_s = " + num(c.projection_s) + " must be > 0");
    const auto taps = static_cast<int>(std::llround(c.projection_s * rec.fs_hz));
    if (4 * static_cast<std::size_t>(taps) + 1 >= rec.samples)
      throw LabDataError("identify.projection_s = " + num(c.projection_s) + " s is too long for a record of " +
                         num(static_cast<double>(rec.samples) / rec.fs_hz) + " s");
    auto p = std::make_shared<LabChannel>(*s.input);
    p->si = project_on_reference(s.input->si, r.si, std::max(taps, 1));
    s.projected = p;
    s.input = p.get();
  }
  auto allowed = [](const std::vector<Role>& roles, Role r) { return std::find(roles.begin(), roles.end(), r) != roles.end(); };
  auto role_list = [](const std::vector<Role>& roles) {
    std::string t;
    for (Role r : roles) t += (t.empty() ? "" : ", ") + std::string(to_string(r));
    return t;
  };
  if (!input_roles.empty() && !allowed(input_roles, s.input->role))
    throw LabDataError("identify.input '" + c.input + "' is a " + to_string(s.input->role) + " channel; " + why +
                       " needs one of: " + role_list(input_roles));
  if (c.outputs.empty()) throw LabDataError("identify.outputs: no output channel named");
  for (const std::string& o : c.outputs) {
    const LabChannel& ch = rec.channel(o);
    if (!output_roles.empty() && !allowed(output_roles, ch.role))
      throw LabDataError("identify.outputs: '" + o + "' is a " + to_string(ch.role) + " channel; " + why +
                         " fits outputs of: " + role_list(output_roles));
    if (&ch == s.input) throw LabDataError("identify.outputs: '" + o + "' is also the input");
    s.outputs.push_back(&ch);
  }
  const double duration = static_cast<double>(rec.samples) / rec.fs_hz;
  if (c.segment_s * c.band_lo_hz < 1.0)
    throw LabDataError("identify.segment_s = " + num(c.segment_s) + " s is shorter than one period of the band's lowest frequency (" +
                       num(c.band_lo_hz) + " Hz): lengthen it or raise identify.band_hz");
  if (duration < 4.0 * c.segment_s)
    throw LabDataError("the record is " + num(duration) + " s long: too short for " + why + " over " + num(c.band_lo_hz) +
                       "-" + num(c.band_hi_hz) + " Hz (it needs at least 4 segments of identify.segment_s = " +
                       num(c.segment_s) + " s)");
  check_excitation(s.input->si, rec.fs_hz, c.band_lo_hz, c.band_hi_hz, c.input, why);
  return s;
}

MeasuredFrf measured_frf(const LabRecord& rec, const FitCommon& c, const Signals& s) {
  const auto L = static_cast<std::size_t>(std::llround(c.segment_s * rec.fs_hz));
  if (L < 16 || L > rec.samples)
    throw LabDataError("identify.segment_s = " + num(c.segment_s) + " s does not fit the record (" +
                       std::to_string(rec.samples) + " samples at " + num(rec.fs_hz) + " Hz)");
  MeasuredFrf m;
  const LabChannel& in = *s.input;
  for (std::size_t j = 0; j < c.outputs.size(); ++j) {
    const FrfEstimate e = h1_estimate(in.si, rec.channel(c.outputs[j]).si, rec.fs_hz, L);
    m.segments = e.segments;
    std::vector<std::complex<double>> h;
    std::vector<double> g2, sig;
    if (j == 0) m.f_hz.clear();
    for (std::size_t k = 1; k < e.f_hz.size(); ++k) {
      if (e.f_hz[k] < c.band_lo_hz || e.f_hz[k] > c.band_hi_hz) continue;
      if (j == 0) m.f_hz.push_back(e.f_hz[k]);
      h.push_back(e.h[k]);
      const double g = std::clamp(e.coherence[k], 1e-6, 0.9999);
      g2.push_back(e.coherence[k]);
      sig.push_back(std::sqrt((1.0 - g) / (2.0 * e.segments * g)));
    }
    m.h.push_back(std::move(h));
    m.coherence.push_back(std::move(g2));
    m.sigma.push_back(std::move(sig));
  }
  if (m.f_hz.size() < 4)
    throw LabDataError("identify.band_hz holds " + std::to_string(m.f_hz.size()) +
                       " FRF bins: widen the band or lengthen identify.segment_s");
  return m;
}

void compare(const Signals& s, const MeasuredFrf* frf, const std::vector<std::vector<double>>& yhat,
             const std::function<std::complex<double>(std::size_t, double)>& h_model, FitResult* result) {
  result->outputs.clear();
  for (std::size_t j = 0; j < s.outputs.size(); ++j) {
    OutputComparison o;
    o.channel = s.outputs[j]->name;
    o.unit = si_unit(s.outputs[j]->quantity);
    o.measured = s.outputs[j]->si;
    o.model = yhat[j];
    remove_trend(o.model.data(), o.model.size(), s.outputs[j]->detrend);  // as the measurement was
    o.fit_percent = fit_percent(o.measured, o.model);
    std::vector<double> r(o.measured.size());
    for (std::size_t k = 0; k < r.size(); ++k) r[k] = o.measured[k] - o.model[k];
    o.whiteness = whiteness(r);
    if (frf) {
      o.f_hz = frf->f_hz;
      o.coherence = frf->coherence[j];
      o.h_measured = frf->h[j];
      std::complex<double> mean = 0.0;
      for (auto h : o.h_measured) mean += h;
      mean /= static_cast<double>(o.h_measured.size());
      double e = 0.0, d = 0.0;
      for (std::size_t k = 0; k < o.f_hz.size(); ++k) {
        o.h_model.push_back(h_model(j, o.f_hz[k]));
        e += std::norm(o.h_measured[k] - o.h_model[k]);
        d += std::norm(o.h_measured[k] - mean);
      }
      o.frf_fit_percent = d > 0.0 ? 100.0 * (1.0 - std::sqrt(e / d)) : 0.0;
    }
    result->outputs.push_back(std::move(o));
  }
}

void finish(const SolveOutcome& outcome, FitResult* result) {
  result->solve = outcome;
  result->parameters = outcome.parameters;
  if (!outcome.converged)
    result->warnings.push_back("the fit did not converge (" + outcome.termination + "): do not use these values");
  for (const FitParameter& p : outcome.parameters)
    if (!p.identifiable) result->warnings.push_back("parameter " + p.name + " is not identifiable from these data: " + p.note);
  for (const FitParameter& p : outcome.parameters)
    if (p.identifiable && std::isfinite(p.std_robust) && p.std > 0.0 && p.std_robust > 2.0 * p.std)
      result->warnings.push_back("parameter " + p.name + ": its standard error allowing for residuals that are not white is " +
                                 num(p.std_robust / p.std) + " times the white-noise one (std_robust in fit.json)");
  for (const OutputComparison& o : result->outputs) {
    if (o.fit_percent < 50.0)
      result->warnings.push_back("output " + o.channel + " fits only " + num(o.fit_percent) + " % in the time domain");
    if (!o.whiteness.white)
      result->warnings.push_back("the residual of " + o.channel + " is not white (" + std::to_string(o.whiteness.outside) +
                                 " of " + std::to_string(o.whiteness.lags) +
                                 " autocorrelation lags outside the 99 % band): the model misses dynamics or the noise is coloured");
  }
}

}  // namespace shakearray::identify
