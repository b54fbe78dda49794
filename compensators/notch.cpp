#include "shakearray/compensators/notch.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<NotchParams>& NotchParams::table() {
  static const ParamTable<NotchParams> t{
      number("gain_s2_per_m", &NotchParams::gain_s2_per_m, "s^2/m", Range::at_least(0.0),
             "resonant feedback gain at the identified frequency"),
      number("damping_ratio", &NotchParams::damping_ratio, "1", Range::half_open(1e-3, 1.0),
             "damping ratio of the resonant band pass"),
      number("memory_s", &NotchParams::memory_s, "s", Range::above(0.0),
             "memory of the frequency identification (recursive least squares with forgetting)"),
      number("smoothing_s", &NotchParams::smoothing_s, "s", Range::above(0.0),
             "time constant with which the band pass follows the identified frequency"),
      number("f_min_hz", &NotchParams::f_min_hz, "Hz", Range::above(0.0),
             "lowest frequency the identification may settle on"),
      number("f_max_hz", &NotchParams::f_max_hz, "Hz", Range::above(0.0),
             "highest frequency the identification may settle on"),
      number("initial_frequency_hz", &NotchParams::initial_frequency_hz, "Hz", Range::above(0.0),
             "where the identification starts"),
      flag("adapt", &NotchParams::adapt,
           "false keeps the band pass at initial_frequency_hz (a fixed, linear compensator)"),
  };
  return t;
}

void NotchParams::validate(double fs) const {
  const std::string w = "compensator";
  check_params(table(), *this, w);
  if (!(f_max_hz > f_min_hz)) check::fail(w, "f_max_hz", f_max_hz, "must be > compensator.f_min_hz");
  const double id_rate = fs / std::max(1.0, std::round(fs / 256.0));  // see the constructor
  if (f_max_hz >= 0.25 * id_rate)
    check::fail(w, "f_max_hz", f_max_hz,
                "must be below " + check::format_value(0.25 * id_rate) + " Hz, a quarter of the identification rate");
  if (initial_frequency_hz < f_min_hz || initial_frequency_hz > f_max_hz)
    check::fail(w, "initial_frequency_hz", initial_frequency_hz, "must be within [f_min_hz, f_max_hz]");
}

AdaptiveNotchCompensator::AdaptiveNotchCompensator(const ModelParams& model, const NotchParams& p, double fs)
    : p_(p), T_(1.0 / fs), st_(static_cast<std::size_t>(model.n_tables())) {
  for (const TableParams& t : model.tables) {
    mass_.push_back(t.mass_kg);
    area_.push_back(t.piston_area_m2);
  }
  decimation_ = std::max(1, static_cast<int>(std::lround(fs / 256.0)));
  Td_ = T_ * decimation_;
  auto theta = [&](double f) { return -2.0 * std::cos(2.0 * std::numbers::pi * f * Td_); };
  theta_lo_ = theta(p_.f_min_hz);
  theta_hi_ = theta(p_.f_max_hz);
  theta0_ = theta(p_.initial_frequency_hz);
  smooth_ = T_ / (p_.smoothing_s + T_);
  lambda_ = 1.0 - Td_ / p_.memory_s;
  reset();
}

void AdaptiveNotchCompensator::reset() noexcept {
  phase_ = 0;
  for (TableState& s : st_) {
    s = TableState{};
    s.theta = theta0_;
    s.f_hz = p_.initial_frequency_hz;
  }
}

double AdaptiveNotchCompensator::identified_frequency_hz(int i) const noexcept {
  const double c = std::clamp(-0.5 * st_[static_cast<std::size_t>(i)].theta, -1.0, 1.0);
  return std::acos(c) / (2.0 * std::numbers::pi * Td_);
}

void AdaptiveNotchCompensator::step(const LoopSignals& in, std::span<double> out) noexcept {
  const bool update = ++phase_ == decimation_;
  if (update) phase_ = 0;
  for (int i = 0; i < in.n_tables; ++i) {
    TableState& s = st_[static_cast<std::size_t>(i)];
    const double am = in.get(i, LoopSignal::kMeasuredAcceleration);
    const double e = am - in.get(i, LoopSignal::kReferenceAcceleration);
    s.sum += mass_[static_cast<std::size_t>(i)] * am -
             area_[static_cast<std::size_t>(i)] * in.get(i, LoopSignal::kMeasuredDeltaP);
    if (update) {  // identification, once per block
      const double ed = s.sum / decimation_;
      s.sum = 0.0;
      s.num = lambda_ * s.num + (ed + s.e2) * s.e1;
      s.den = lambda_ * s.den + s.e1 * s.e1;
      if (p_.adapt && s.den > 1e-300)
        s.theta = std::clamp(-s.num / s.den, theta_lo_, theta_hi_);  // rises with frequency
      s.e2 = s.e1, s.e1 = ed;
    }
    // Band pass at the (smoothed) identified frequency, bilinear with the centre prewarped.
    s.f_hz += smooth_ * (identified_frequency_hz(i) - s.f_hz);
    const double w = 2.0 * std::numbers::pi * s.f_hz;
    const double K = w / std::tan(0.5 * w * T_);
    const double a = 2.0 * p_.damping_ratio * w;
    const double d0 = K * K + a * K + w * w;
    const double b0 = a * K / d0, b2 = -b0;
    const double a1 = 2.0 * (w * w - K * K) / d0, a2 = (K * K - a * K + w * w) / d0;
    const double bp = b0 * e + b2 * s.bx2 - a1 * s.by1 - a2 * s.by2;
    s.bx2 = s.bx1, s.bx1 = e, s.by2 = s.by1, s.by1 = bp;
    out[static_cast<std::size_t>(i)] = -p_.gain_s2_per_m * bp;
  }
}

void register_notch(CompensatorRegistry& r) {
  r.add(needs_hydraulic_model(
      "it tracks the table's oil-column resonance",
      compensator_entry<NotchParams>(
      "notch",
      "adaptive notch compensation (after Seki et al.): an adaptive notch filter identifies the interaction "
      "frequency online from the measured interaction force; a resonant feedback on the acceleration error at that "
      "frequency suppresses it",
      NotchParams::table(), [](const NotchParams& p, const CompensatorContext& ctx) {
        return std::make_unique<AdaptiveNotchCompensator>(*ctx.model, p, ctx.sample_rate_hz);
      })));
}

}  // namespace shakearray
