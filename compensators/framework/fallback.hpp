#pragma once
// The compensator fallback: a guard around any compensator that watches the measured
// signals it reads and, on the first implausible one, ramps its correction out and turns it
// off for the rest of the run (FFC "disables itself" instead of driving the tables with a
// force estimate from a failed sensor). TVC goes on alone; the event is logged (events()).
// Experiments wrap every configured compensator in it while [safety] fallback = true.
//
// The detection rule. At each tick, for every table and every measured signal y the
// compensator requires (measured_displacement, _velocity, _acceleration, _delta_p, _force,
// as the compensator reads them: with its gain errors alpha, gamma), y is implausible when
//   range        y is not finite, or |y| >= 0.99 of its full scale: the ADC ranges of
//                [simulate] (adc_range_*) for displacement, velocity and acceleration, the
//                supply pressure P_s for delta_p (|p_L| <= P_s physically) and A_p P_s for
//                the force;
//   jump         |y_k - y_(k-1)| > its largest plausible change in one tick T:
//                acceleration  fallback_acceleration_slew_m_s3 T,
//                velocity      2 a_fs T and displacement 2 v_fs T (full scales a_fs, v_fs),
//                delta_p       2 (4 beta / V)(2 k_q + A_p v_fs + K_ce P_s) T, the hydraulic
//                              continuity equation at twice the full valve opening, and
//                              A_p times it for the force;
//   frozen       y is bit for bit unchanged for fallback_frozen_s while the table's reference
//                acceleration changed at every one of those ticks (a live sensor on a
//                moving table always changes; a dropped or stuck one does not);
//   force jump   (a table whose acceleration and delta_p, or force, the compensator reads)
//                the interaction force they give, F = M_T a - A_p p (or M_T a - F_m), the
//                specimen's push on the table as FFC estimates it, changes in one tick by
//                more than 2 T (sum|K| v_fs + sum|C| a_fs) + M_T 0.5 m/s^2: the specimen's
//                force can change no faster (K, C its stiffness and damping rows at the
//                table's attachments), the second term a floor for the sensors' noise. The
//                two sensors share one model, so a healthy pair gives a smooth F; a spike or
//                a burst of noise on either does not;
//   inconsistent (acceleration and velocity, when the compensator reads either) over the
//                last W = fallback_window_s fs ticks,
//                  r = (v_k - v_(k-W)) - T sum_(j=k-W+1..k) (a_j + a_(j-1)) / 2
//                has |r| > fallback_consistency_m_s + fallback_consistency_rel T sum |a_j|.
//                The velocity and acceleration sensors share one model, so a_m = dv_m/dt and
//                r is the trapezoid's error alone (of order W T^3 a''/12) plus noise: a
//                failed accelerometer (or velocity transducer) breaks it. The relative term
//                lets a gain error alpha up to rel / (1 + rel) (26 % at 0.35) pass as the
//                sensor error a compensator is meant to survive.
// A drift or a slowly growing gain error on delta_p breaks none of these until it nears the
// supply pressure (or moves F faster than the specimen can): the guard does not see it
// (the fault suite reports which faults it sees).
// Once detected, the compensator is no longer stepped (its inputs are not to be trusted):
// its last correction is held and multiplied by a ramp from 1 to 0 over fallback_ramp_s,
// then the correction is zero until reset().

#include <memory>
#include <vector>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/model.hpp"
#include "shakearray/core/simulation_options.hpp"

namespace shakearray {

/// Full scale and largest one-tick change of each measured signal (kMeasuredSignals order),
/// per table, as the rule above states them.
struct GuardLimits {
  std::vector<double> range, jump;             // 5 N, table-major
  std::vector<double> force_jump, mass, area;  // per table: the force-jump bound [N], M_T, A_p
};
[[nodiscard]] GuardLimits guard_limits(const ModelParams& model, const SimulationOptions& options);

/// The compensator inside a guard, or `c` itself if it is not one (nullptr for nullptr).
class GuardedCompensator;
[[nodiscard]] Compensator* unguarded(Compensator* c) noexcept;
[[nodiscard]] const Compensator* unguarded(const Compensator* c) noexcept;

class GuardedCompensator final : public Compensator {
 public:
  GuardedCompensator(std::unique_ptr<Compensator> inner, const FallbackRule& rule, GuardLimits limits, int n_tables,
                     double sample_rate_hz);
  [[nodiscard]] std::string_view name() const noexcept override { return inner_->name(); }
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  void step_with_command(const LoopSignals& in, std::span<double> command_correction,
                         std::span<double> drive_correction) noexcept override;
  [[nodiscard]] unsigned ports() const noexcept override { return inner_->ports(); }
  [[nodiscard]] std::vector<std::string> required_signals() const override { return inner_->required_signals(); }
  [[nodiscard]] const StateSpace* realization() const noexcept override { return inner_->realization(); }
  [[nodiscard]] DiscreteRealization discrete_realization() const noexcept override {
    return inner_->discrete_realization();
  }
  [[nodiscard]] std::vector<EstimateTrack> estimates() const override { return inner_->estimates(); }
  [[nodiscard]] std::vector<CompensatorEvent> events() const override;
  [[nodiscard]] const Compensator& inner() const noexcept { return *inner_; }
  [[nodiscard]] Compensator& inner() noexcept { return *inner_; }
  /// The time of the fallback since reset(); < 0: none.
  [[nodiscard]] double fallback_at_s() const noexcept { return detected_ ? detected_t_ : -1.0; }

 private:
  struct ForceWatch {
    int table = 0;
    bool load_cell = false;  // F from the force signal, else from delta_p
    double mass = 0.0, area = 0.0, jump = 0.0, last = 0.0;
  };
  struct Watched {
    int table = 0;
    LoopSignal signal{};
    double range = 0.0, jump = 0.0;
    double last = 0.0;
    long long unchanged = 0;
  };
  void detect(int table, LoopSignal s, const char* rule, double value, double limit, double t) noexcept;
  void check_consistency(const LoopSignals& in) noexcept;
  std::unique_ptr<Compensator> inner_;
  FallbackRule rule_;
  int n_tables_ = 0;
  double T_ = 0.0;
  long long frozen_ticks_ = 0, ramp_ticks_ = 0;
  int window_ = 0;
  bool check_consistency_ = false;
  std::vector<Watched> watched_;
  std::vector<ForceWatch> forces_;
  std::vector<double> ref_last_;
  std::vector<long long> ref_moving_;  // per table: ticks in a row the reference acceleration changed
  // Per table, rings of the window: velocities (window_ + 1), trapezoids T (a_j + a_(j-1))/2
  // and T |a_j| (window_ each), their running sums, and the last acceleration.
  std::vector<double> vel_ring_, trap_ring_, abs_ring_, trap_sum_, abs_sum_, acc_last_;
  std::vector<double> held_, held_command_;  // the last corrections before the fallback
  std::vector<double> command_scratch_;      // step()'s command correction, discarded
  long long tick_ = 0;
  std::size_t slot_ = 0, vslot_ = 0;  // tick_ mod window_, and mod window_ + 1
  bool detected_ = false;
  long long detected_tick_ = 0;
  // The fallback, as recorded in step() (no allocation); events() describes it.
  double detected_t_ = 0.0, detected_value_ = 0.0, detected_limit_ = 0.0;
  int detected_table_ = 0;
  LoopSignal detected_signal_{};
  const char* detected_rule_ = "";
};

}  // namespace shakearray
