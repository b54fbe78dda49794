#pragma once
// Adaptive notch compensation, after Seki et al. (the seed paper's refs. [18, 19]): an
// adaptive notch filter identifies online the frequency at which the specimen disturbs
// each table, and a resonant feedback tuned to that frequency suppresses it.
//
// Per table i:
//   identification  on the measured interaction force F = M_T a_m - A_p p_m (the specimen's
//                   pull, whose dominant frequency is the interaction's; the tracking error
//                   itself is dominated by TVC's own roll-off), the adaptive notch N(z) = 1 + theta z^-1 + z^-2, theta
//                   = -2 cos(w T_d), whose zeros sit on the unit circle at +-w, placed to minimize its output power:
//                   recursive least squares with forgetting,
//                     theta = -sum lambda^j (e[k-j] + e[k-j-2]) e[k-j-1] / sum lambda^j e[k-j-1]^2,
//                   exact for a single sinusoid (e[k] + e[k-2] = 2 cos(w T_d) e[k-1]; here e
//                   stands for F). It runs on F block-averaged down to about 256 Hz (at 4096 Hz theta would move by
//                   only 4e-5 per Hz); theta is kept within [f_min_hz, f_max_hz], and the memory 1 / (1 - lambda) is
//                   memory_s.
//   compensation    correction = -gain * BP(z) e on the tracking error e = a_m - a_r, BP the
//                   bilinear band pass
//                     (2 zeta w s) / (s^2 + 2 zeta w s + w^2)   at the identified w,
//                   which follows the identification through a first-order low pass of time
//                   constant smoothing_s (unit gain and zero phase at w).
// Adaptive, so it has no fixed realization: its frequency view is an H1 estimate from the
// time view (core/signal.hpp), as a lab would measure it.

#include <vector>

#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct NotchParams {
  double gain_s2_per_m = 0.02;  // drive per m/s^2 of error at the identified frequency
  double damping_ratio = 0.1;   // of the band pass
  double memory_s = 2.0;        // forgetting of the identification
  double smoothing_s = 0.5;     // time constant of the frequency the band pass uses
  double f_min_hz = 1.0, f_max_hz = 40.0;
  double initial_frequency_hz = 5.0;
  bool adapt = true;  // false: the band pass stays at initial_frequency_hz (LTI)
  [[nodiscard]] static const ParamTable<NotchParams>& table();
  /// The table's limits, f_max_hz > f_min_hz, f_max_hz below a quarter of the
  /// identification rate, initial_frequency_hz within [f_min_hz, f_max_hz].
  void validate(double sample_rate_hz) const;
};

class AdaptiveNotchCompensator final : public Compensator {
 public:
  AdaptiveNotchCompensator(const ModelParams& model, const NotchParams& p, double sample_rate_hz);
  [[nodiscard]] std::string_view name() const noexcept override { return "notch"; }
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override {
    return {"measured_acceleration", "reference_acceleration", "measured_delta_p"};
  }
  /// The frequency identified so far for table i [Hz] (before the smoothing).
  [[nodiscard]] double identified_frequency_hz(int table) const noexcept;

 private:
  struct TableState {
    double theta = 0.0, e1 = 0.0, e2 = 0.0, num = 0.0, den = 0.0, f_hz = 0.0, sum = 0.0;
    double bx1 = 0.0, bx2 = 0.0, by1 = 0.0, by2 = 0.0;  // band-pass memory
  };
  NotchParams p_;
  double T_ = 0.0, Td_ = 0.0, theta_lo_ = 0.0, theta_hi_ = 0.0, theta0_ = 0.0, smooth_ = 0.0, lambda_ = 0.0;
  int decimation_ = 1, phase_ = 0;
  std::vector<TableState> st_;
  std::vector<double> mass_, area_;
};

void register_notch(CompensatorRegistry& r);

}  // namespace shakearray
