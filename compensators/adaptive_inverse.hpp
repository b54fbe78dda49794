#pragma once
// Adaptive inverse compensation ("adaptive_inverse"), after C. Chen and J. M. Ricles (2009:
// inverse compensation) and C. Chen, J. M. Ricles and T. Guo (J. Eng. Mech. 2012: its
// tracking-error-based adaptation). The table is taken to follow its command as the
// discrete first-order model  x_m(z) / x_c(z) = z / (alpha z - (alpha - 1)),  alpha - 1
// its delay in ticks, and is given the command through that model's inverse,
//   c[n] = alpha r[n] - (alpha - 1) r[n - 1],
// on every table's reference acceleration, velocity and displacement (the command port:
// core/compensator.hpp). With alpha fixed this is the first-order polynomial extrapolation
// over alpha - 1 ticks; what this compensator adds is alpha's adaptation to the delay the
// table shows, per table, from its tracking indicator (after Mercan and Ricles): the area
// the pair (target, measured displacement) encloses, by the trapezoid rule,
//   TI[n] = TI[n-1] + (1/2) [(x_t[n] + x_t[n-1]) (x_m[n] - x_m[n-1]) - (x_m[n] + x_m[n-1]) (x_t[n] - x_t[n-1])],
// signed so that it grows while the table lags its target (x_m = sin(t - phi) against
// x_t = sin t gives dTI/dt = sin phi) and falls while it leads. Here x_t is the
// reference displacement (the target, not the command; `track = "acceleration"` takes the
// reference and measured accelerations instead, which on the default table over-advances:
// the acceleration's area is weighted to its high frequencies, where TVC's lag is larger
// than a delay's), and TI is divided by the target's
// running mean square (over 1 s) so that the gains are dimensionless whatever the motion's
// size (our choice; the papers' gains are in their tests' units). Then
//   alpha[n] = alpha_0 + k_p TI'[n] + k_i T sum_k TI'[k],   bounded to [1, 1 + 0.1 fs],
// alpha_0 = 1 + delay_s fs. It needs no model and runs on any plant; it is adaptive (no
// fixed realization: its frequency view is an H1 estimate from the time view).
//
// What it does here (measured, `shakearray simulate --set compensator.name=adaptive_inverse`):
// on a table that is a delay behind fast dynamics it finds the delay (tested); on the
// default table under TVC it does little: TVC holds the displacement close to its target
// at the frequencies that carry it, so the displacement's indicator sees almost none of
// the 6 ms the acceleration lags. From delay_s = 0 it ends near TVC alone (J2 29.4 %
// against 29.7 %); from the default 6 ms, J2 is 24.8 %, the fixed first-order
// extrapolation's (24.77 %).

#include <string>

#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct AdaptiveInverseParams {
  double delay_s = 0.006;  // alpha_0 - 1 ticks: the initial estimate of the delay
  double kp = 50.0;        // gain on TI' [ticks] (TI' is itself the area so far: an integral action)
  double ki = 0.0;         // gain on TI''s integral [ticks per second]
  std::string track = "displacement";  // the pair TI is of: displacement (the papers') or acceleration
  [[nodiscard]] static const ParamTable<AdaptiveInverseParams>& table();
  void validate(double sample_rate_hz) const;
};

class AdaptiveInverseCompensation final : public Compensator {
 public:
  AdaptiveInverseCompensation(int n_tables, const AdaptiveInverseParams& p, double sample_rate_hz);
  [[nodiscard]] std::string_view name() const noexcept override { return "adaptive_inverse"; }
  void reset() noexcept override;
  [[nodiscard]] unsigned ports() const noexcept override { return kCommandPort; }
  void step_with_command(const LoopSignals& in, std::span<double> command, std::span<double> drive) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override {
    return {"reference_acceleration", "reference_velocity", "reference_displacement",
            p_.track == "acceleration" ? "measured_acceleration" : "measured_displacement"};
  }
  /// Each table's alpha now.
  [[nodiscard]] const std::vector<double>& alpha() const noexcept { return alpha_; }

 private:
  AdaptiveInverseParams p_;
  int N_ = 0;
  double fs_ = 0.0, alpha0_ = 1.0, alpha_max_ = 1.0, power_rate_ = 0.0;
  std::vector<double> alpha_, ti_, ti_sum_, power_;
  std::vector<double> last_ref_;                 // 3 per table: r[n - 1]
  std::vector<double> last_target_, last_measured_;
  LoopSignal track_target_ = LoopSignal::kReferenceDisplacement, track_measured_ = LoopSignal::kMeasuredDisplacement;
  bool first_ = true;
};

void register_adaptive_inverse(CompensatorRegistry& r);

}  // namespace shakearray
