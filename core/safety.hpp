#pragma once
// Safety in the time view (core/simulator.hpp): controller interlocks, injected sensor
// faults, and the events a run records.
//
// Interlocks are the limit and error detectors of a real controller (an MTS controller's,
// for one): each watches one signal of one table (or of every table) as the controller sees
// it, sensor faults included, and trips when |signal| > limit:
//   stroke          the measured displacement x_m [m]
//   velocity        the measured velocity v_m [m/s]
//   acceleration    the measured acceleration a_m [m/s^2]
//   force           the measured actuator force A_p p_m [N]
//   delta_p         the measured load pressure p_m [Pa]
//   drive           the controller's valve drive, TVC and compensator, before saturation [1]
//   tracking_error  the displacement error |d_r - x_m| (the error detector of the loop) [m]
// A trip's action:
//   indicate         the trip is recorded; the run goes on
//   controlled_stop  the valve drive is ramped linearly to zero over SafetyOptions::stop_ramp_s
//   immediate_stop   the valve drive is zero from the tripping tick on (the valve closes,
//                    the actuator locks hydraulically)
// After a stop the run goes on with zero drive for after_stop_s (so the log shows how the
// tables came to rest) and then ends, status kInterlock; everything up to then is logged.
// Each limit trips once per table (its first crossing is recorded); a stop already under
// way is not restarted, but an immediate stop cuts a controlled one short.
//
// Sensor faults act on the signal the controller receives (after the sensor model, noise
// and the ADC): a dropped link, a failed transducer. Each is on one sensor of one table:
// displacement, velocity, acceleration, delta_p or force (force is the load cell's A_p p_m;
// a delta_p fault reaches the force signal too). From onset_s for duration_s (0: to the
// end of the run):
//   dropout   mode "hold": the last value before the onset; mode "zero": 0
//   stuck     the reading is `value` [the sensor's SI unit]
//   spikes    single-tick spikes of +-amplitude, random sign, at Poisson times of mean rate
//             spike_rate_hz
//   drift     an offset growing as rate (t - onset) [unit/s]
//   gain      a gain error growing in time: y (1 + rate (t - onset)) [1/s]
//   noise     a burst of Gaussian noise of standard deviation `amplitude`
// Every random draw comes from the fault's own generator, seeded by its `seed`.

#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "shakearray/core/param_table.hpp"
#include "shakearray/core/compensator.hpp"

namespace shakearray {

enum class InterlockSignal { kStroke, kVelocity, kAcceleration, kForce, kDeltaP, kDrive, kTrackingError };
enum class InterlockAction { kIndicate, kControlledStop, kImmediateStop };
[[nodiscard]] std::string_view to_string(InterlockSignal s) noexcept;
[[nodiscard]] std::string_view to_string(InterlockAction a) noexcept;
/// The unit of a signal's limit: "m", "m/s", ...
[[nodiscard]] std::string_view unit_of(InterlockSignal s) noexcept;
/// Throw std::invalid_argument naming `where`, the value and the known names.
[[nodiscard]] InterlockSignal parse_interlock_signal(const std::string& text, const std::string& where);
[[nodiscard]] InterlockAction parse_interlock_action(const std::string& text, const std::string& where);

struct InterlockLimit {
  std::string name;  // the config's [interlock.NAME]
  InterlockSignal signal = InterlockSignal::kStroke;
  double limit = 0.0;  // trips when |signal| > limit, in unit_of(signal)
  InterlockAction action = InterlockAction::kIndicate;
  int table = 0;  // 1-based; 0 = every table
};

enum class FaultType { kDropout, kStuck, kSpikes, kDrift, kGain, kNoise };
[[nodiscard]] std::string_view to_string(FaultType t) noexcept;
[[nodiscard]] FaultType parse_fault_type(const std::string& text, const std::string& where);
/// The sensors a fault may be on: the measured signals of the loop (loop_signals.hpp).
/// "displacement" -> kMeasuredDisplacement, ..., "force" -> kMeasuredForce.
[[nodiscard]] LoopSignal parse_fault_sensor(const std::string& text, const std::string& where);
[[nodiscard]] std::string_view sensor_name(LoopSignal measured) noexcept;

struct SensorFault {
  std::string name;  // the config's [fault.NAME]
  int table = 1;     // 1-based
  LoopSignal sensor = LoopSignal::kMeasuredAcceleration;
  FaultType type = FaultType::kDropout;
  bool zero = false;        // dropout: zeroed (else held)
  double onset_s = 0.0;     // >= 0
  double duration_s = 0.0;  // 0: to the end
  double value = 0.0;       // stuck
  double amplitude = 0.0;   // spikes, noise
  double rate = 0.0;        // drift [unit/s], gain [1/s]
  double spike_rate_hz = 0.0;
  std::uint64_t seed = 1;
};

/// The compensator fallback's settings ([safety] fallback_*; the rule is stated in
/// compensators/framework/fallback.hpp, which applies it to every configured compensator).
struct FallbackRule {
  bool enabled = true;
  double ramp_s = 0.05;                 // the correction ramped out over this
  double frozen_s = 0.02;               // a reading unchanged this long while the reference moves
  double window_s = 0.01;               // acceleration-velocity consistency window
  double consistency_m_s = 2e-3;        // its absolute tolerance
  double consistency_rel = 0.35;        // and relative, of the window's integral of |a|
  double acceleration_slew_m_s3 = 4e4;  // the largest plausible change of a_m per second
  /// The [safety] keys fallback, fallback_ramp_s, ... of these fields.
  [[nodiscard]] static const ParamTable<FallbackRule>& table();
  void validate(double sample_rate_hz) const;
};

struct SafetyOptions {
  std::vector<InterlockLimit> interlocks;
  std::vector<SensorFault> faults;
  double stop_ramp_s = 0.5;   // controlled stop
  double after_stop_s = 0.5;  // logged after the drive reaches zero
  FallbackRule fallback;
  /// The [safety] keys stop_ramp_s and after_stop_s.
  [[nodiscard]] static const ParamTable<SafetyOptions>& table();
  /// Throws std::invalid_argument naming the interlock or fault, the field and the limit.
  void validate(int n_tables) const;
};

/// What a run records: a trip, a compensator's fallback, a fault's onset.
struct SafetyEvent {
  enum class Kind { kInterlock, kFallback, kFault };
  Kind kind = Kind::kInterlock;
  double t_s = 0.0;
  int table = 0;       // 1-based (0: none)
  std::string name;    // the interlock's or fault's name; the compensator's for a fallback
  std::string signal;  // "velocity", "measured_acceleration", ...
  double value = 0.0, limit = 0.0;
  std::string detail;  // the action; the fallback's rule; the fault's type
  /// One sentence: "interlock 'vel' tripped at t = 3.2100 s: table 2 velocity 0.8012 m/s > 0.8 m/s; controlled stop".
  [[nodiscard]] std::string describe() const;
};
[[nodiscard]] std::string_view to_string(SafetyEvent::Kind k) noexcept;

/// Applies the faults to the measurements m (5N, loop_signals.hpp order) of each tick.
/// Allocates nothing after construction.
class FaultInjector {
 public:
  FaultInjector() = default;
  FaultInjector(std::span<const SensorFault> faults, int n_tables, double sample_rate_hz);
  void reset() noexcept;
  /// Tick k: m is modified in place. A delta_p fault's table gets force = area * p again.
  void apply(std::size_t k, Eigen::Ref<Eigen::VectorXd> m, std::span<const double> piston_area) noexcept;
  /// The onset tick of each fault that has begun, in fault order; -1: not yet.
  [[nodiscard]] std::span<const long long> began() const noexcept { return began_; }
  [[nodiscard]] bool empty() const noexcept { return faults_.empty(); }
  /// Fault n in began()'s order.
  [[nodiscard]] const SensorFault& fault(std::size_t n) const noexcept { return faults_[n].f; }

 private:
  struct State {
    SensorFault f;
    long long onset = 0, end = 0;  // ticks [onset, end); end < 0: none
    Eigen::Index index = 0;        // in m
    double held = 0.0, last = 0.0;
    long long next_spike = 0;
    std::mt19937_64 rng;
    std::normal_distribution<double> normal{0.0, 1.0};
  };
  void schedule_spike(State& s, long long from) noexcept;
  std::vector<State> faults_;
  std::vector<long long> began_;
  double T_ = 0.0;
};

}  // namespace shakearray
