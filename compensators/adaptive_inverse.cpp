#include "shakearray/compensators/adaptive_inverse.hpp"

#include <algorithm>
#include <cmath>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<AdaptiveInverseParams>& AdaptiveInverseParams::table() {
  static const ParamTable<AdaptiveInverseParams> t{
      number("delay_s", &AdaptiveInverseParams::delay_s, "s", Range::closed(0.0, 0.1),
             "the initial estimate of the table's delay (alpha_0 = 1 + delay_s fs)"),
      number("kp", &AdaptiveInverseParams::kp, "1", Range::closed(0.0, 1e4),
             "proportional gain of alpha on the normalized tracking indicator [ticks]"),
      number("ki", &AdaptiveInverseParams::ki, "1/s", Range::closed(0.0, 1e5),
             "integral gain of alpha on the normalized tracking indicator [ticks per second]"),
      text("track", &AdaptiveInverseParams::track,
           "the signal whose tracking alpha follows: \"displacement\" (as in the papers) or \"acceleration\""),
  };
  return t;
}

void AdaptiveInverseParams::validate(double) const {
  check_params(table(), *this, "compensator");
  if (track != "acceleration" && track != "displacement")
    throw std::invalid_argument("compensator.track = \"" + track + "\" must be \"acceleration\" or \"displacement\"");
}

AdaptiveInverseCompensation::AdaptiveInverseCompensation(int N, const AdaptiveInverseParams& p, double fs)
    : p_(p), N_(N), fs_(fs) {
  p_.validate(fs);
  const bool acc = p_.track == "acceleration";
  track_target_ = acc ? LoopSignal::kReferenceAcceleration : LoopSignal::kReferenceDisplacement;
  track_measured_ = acc ? LoopSignal::kMeasuredAcceleration : LoopSignal::kMeasuredDisplacement;
  alpha0_ = 1.0 + p_.delay_s * fs;
  alpha_max_ = 1.0 + 0.1 * fs;
  power_rate_ = 1.0 / fs;  // a 1 s running mean
  const auto n = static_cast<std::size_t>(N);
  alpha_.assign(n, alpha0_);
  ti_.assign(n, 0.0);
  ti_sum_.assign(n, 0.0);
  power_.assign(n, 0.0);
  last_ref_.assign(n * kCommandPerTable, 0.0);
  last_target_.assign(n, 0.0);
  last_measured_.assign(n, 0.0);
}

void AdaptiveInverseCompensation::reset() noexcept {
  std::fill(alpha_.begin(), alpha_.end(), alpha0_);
  for (auto* v : {&ti_, &ti_sum_, &power_, &last_ref_, &last_target_, &last_measured_})
    std::fill(v->begin(), v->end(), 0.0);
  first_ = true;
}

void AdaptiveInverseCompensation::step_with_command(const LoopSignals& in, std::span<double> command,
                                                    std::span<double> drive) noexcept {
  static constexpr LoopSignal refs[kCommandPerTable] = {
      LoopSignal::kReferenceAcceleration, LoopSignal::kReferenceVelocity, LoopSignal::kReferenceDisplacement};
  for (double& d : drive) d = 0.0;
  for (int i = 0; i < N_; ++i) {
    const auto t = static_cast<std::size_t>(i);
    const double xt = in.get(i, track_target_), xm = in.get(i, track_measured_);
    if (!first_) {
      // The tracking indicator, normalized by the target's running mean square.
      ti_[t] += 0.5 * ((xt + last_target_[t]) * (xm - last_measured_[t]) - (xm + last_measured_[t]) * (xt - last_target_[t]));
      power_[t] += power_rate_ * (xt * xt - power_[t]);
      const double ti = power_[t] > 0.0 ? ti_[t] / power_[t] : 0.0;
      ti_sum_[t] += ti / fs_;
      const double a = alpha0_ + p_.kp * ti + p_.ki * ti_sum_[t];
      alpha_[t] = std::isfinite(a) ? std::clamp(a, 1.0, alpha_max_) : alpha0_;
    }
    last_target_[t] = xt;
    last_measured_[t] = xm;
    // c = alpha r[n] - (alpha - 1) r[n - 1]: the correction (alpha - 1)(r[n] - r[n - 1]).
    for (int k = 0; k < kCommandPerTable; ++k) {
      const std::size_t at = t * kCommandPerTable + static_cast<std::size_t>(k);
      const double r = in.get(i, refs[k]);
      command[at] = (alpha_[t] - 1.0) * (r - last_ref_[at]);  // r[-1] = 0: at rest before the run
      last_ref_[at] = r;
    }
  }
  first_ = false;
}

void register_adaptive_inverse(CompensatorRegistry& r) {
  r.add(compensator_entry<AdaptiveInverseParams>(
      "adaptive_inverse",
      "adaptive inverse compensation (Chen and Ricles 2009; Chen, Ricles and Guo 2012): the command through the "
      "inverse of a first-order delay model whose alpha follows the tracking indicator, on the command port",
      AdaptiveInverseParams::table(), [](const AdaptiveInverseParams& p, const CompensatorContext& ctx) {
        return std::make_unique<AdaptiveInverseCompensation>(ctx.model->n_tables(), p, ctx.sample_rate_hz);
      }));
}

}  // namespace shakearray
