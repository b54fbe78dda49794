#pragma once
// The extension point: a compensator reads every table's signals at one controller tick
// and returns a correction for each table's drive. The loop defines this contract, so it
// lives in core; compensators/ implements it (built-ins and the registry).
//
// Writing one (see examples/01_own_compensator.cpp):
//
//   struct MyParams {                       // units in the field names
//     double gain_s2_per_m = 0.001;
//     static const ParamTable<MyParams>& table();   // name, member, unit, limits, help: once
//   };
//   class MyCompensator final : public Compensator {
//    public:
//     explicit MyCompensator(MyParams p) : p_(p) {}
//     std::string_view name() const noexcept override { return "mine"; }
//     void reset() noexcept override {}
//     void step(const LoopSignals& in, std::span<double> drive) noexcept override {
//       for (int i = 0; i < in.n_tables; ++i)
//         drive[i] = -p_.gain_s2_per_m * in.get(i, LoopSignal::kMeasuredAcceleration);
//     }
//     std::vector<std::string> required_signals() const override { return {"measured_acceleration"}; }
//    private:
//     MyParams p_;
//   };
//   registry.add(compensator_entry<MyParams>("mine", "what it does", MyParams::table(),
//       [](const MyParams& p, const CompensatorContext&) { return std::make_unique<MyCompensator>(p); }));
//
// Rules: step() is noexcept and allocates nothing (size buffers in the constructor); a
// linear time-invariant compensator derives from LtiCompensator (compensators/framework/lti.hpp)
// and so gives the frequency view its exact continuous-time realization; parameters live
// in a value struct described once by a ParamTable (core/param_table.hpp), with a
// validate() for what the table cannot say (limits that depend on another field or the
// sample rate). The conformance suite (experiments/runs/conformance.hpp) checks every rule
// that can be checked, for any registered compensator.

#include <iterator>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Dense>

#include "shakearray/core/param_table.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray {

/// The signals a compensator can read, per table, at one tick. Appending a signal here
/// breaks no existing compensator.
enum class LoopSignal : int {
  kReferenceAcceleration,  // [m/s^2], the consistent references fed to TVC
  kReferenceVelocity,      // [m/s]
  kReferenceDisplacement,  // [m]
  kMeasuredDisplacement,   // [m], through the sensor model
  kMeasuredVelocity,       // [m/s]
  kMeasuredAcceleration,   // [m/s^2]
  kMeasuredDeltaP,         // [Pa], differential-pressure sensor
  kMeasuredForce,          // [N], actuator load cell
  kTvcDrive,               // [1], the TVC drive before any compensation
  kCount
};
inline constexpr int kLoopSignalsPerTable = static_cast<int>(LoopSignal::kCount);

inline constexpr std::string_view kLoopSignalNames[] = {
    "reference_acceleration", "reference_velocity", "reference_displacement",
    "measured_displacement",  "measured_velocity",  "measured_acceleration",
    "measured_delta_p",       "measured_force",     "tvc_drive"};
static_assert(std::size(kLoopSignalNames) == kLoopSignalsPerTable);

/// "measured_acceleration" and so on; the config and the realizations use these names,
/// prefixed by the table: "table2.measured_delta_p".
[[nodiscard]] inline std::string_view loop_signal_name(LoopSignal s) noexcept {
  return kLoopSignalNames[static_cast<int>(s)];
}
/// Throws std::invalid_argument naming the signal and the known ones.
[[nodiscard]] inline LoopSignal parse_loop_signal(std::string_view name) {
  for (int i = 0; i < kLoopSignalsPerTable; ++i)
    if (kLoopSignalNames[i] == name) return static_cast<LoopSignal>(i);
  std::string known;
  for (auto n : kLoopSignalNames) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown loop signal '" + std::string(name) + "' (known: " + known + ")");
}

/// Where table `table`'s signal `s` sits in LoopSignals::values (table-major).
[[nodiscard]] constexpr std::size_t loop_signal_index(int table, LoopSignal s) noexcept {
  return static_cast<std::size_t>(table * kLoopSignalsPerTable + static_cast<int>(s));
}

/// "table3.measured_force" -> {2, kMeasuredForce}. Throws std::invalid_argument for a name
/// not of the form table<N>.<signal> or an unknown signal.
struct TableSignal {
  int table = 0;  // 0-based
  std::string signal;
};
[[nodiscard]] TableSignal split_table_signal(const std::string& name);
[[nodiscard]] inline std::size_t loop_signal_index(const std::string& name) {
  const TableSignal ts = split_table_signal(name);
  return loop_signal_index(ts.table, parse_loop_signal(ts.signal));
}

struct LoopSignals {
  int n_tables = 0;
  double t_s = 0.0;                // time of this tick
  double dt_s = 0.0;               // controller period
  std::span<const double> values;  // n_tables x kLoopSignalsPerTable, table-major
  [[nodiscard]] double get(int table, LoopSignal s) const noexcept { return values[loop_signal_index(table, s)]; }
};

/// The time-view form of an LTI compensator: z[k+1] = Ad z[k] + Bd u[k], y[k] = Cd z[k] +
/// Dd u[k], input k read from LoopSignals::values[input_indices[k]], output j added to the
/// drive of table output_tables[j]. The digital loop's frequency view uses it.
struct DiscreteRealization {
  const Eigen::MatrixXd* Ad = nullptr;
  const Eigen::MatrixXd* Bd = nullptr;
  const Eigen::MatrixXd* Cd = nullptr;
  const Eigen::MatrixXd* Dd = nullptr;
  std::span<const std::size_t> input_indices, output_tables;
  /// Where each output goes: 0 the table's drive, 1 + k its command value k (acceleration,
  /// velocity, displacement). Empty: every output to the drive.
  std::span<const int> output_ports;
};

/// One online estimate of an adaptive compensator against time (compensators/framework/online_estimator.hpp).
struct EstimateTrack {
  std::string name;  // "table1.bulk_modulus_pa"
  std::string unit;
  std::vector<double> t_s, value;  // when each estimate came into use, and its value
};

/// A compensator's own event during a run: a fallback on an implausible signal
/// (compensators/framework/fallback.hpp), with the rule that fired.
struct CompensatorEvent {
  double t_s = 0.0;
  int table = 0;       // 1-based
  std::string signal;  // "measured_acceleration"
  std::string rule;    // "range", "jump", "frozen", "inconsistent with the velocity"
  double value = 0.0, limit = 0.0;
};

/// What a compensator may write each tick (Compensator::ports()): a correction of each
/// table's drive, and a correction of each table's command (its reference a, v, d). The
/// loop's order within a tick: sensors, then TVC's drive from the reference, then the
/// compensator (or each member of a chain in turn, each seeing the reference and TVC's drive
/// as the members before it shaped them: compensators/framework/chain.hpp), then the drive
/// is TVC's reference gains on the shaped reference, less its feedback, plus every drive
/// correction; then saturation and the computational delay.
enum CompensatorPort : unsigned { kDrivePort = 1u, kCommandPort = 2u };
/// The values of the command port per table, in their order.
inline constexpr int kCommandPerTable = 3;  // acceleration, velocity, displacement
inline constexpr std::string_view kCommandNames[] = {"command_acceleration", "command_velocity",
                                                     "command_displacement"};
/// The port of a realization's output, by its signal name without the table: 0 for
/// "drive_correction", 1 + k for kCommandNames[k], -1 for neither.
[[nodiscard]] constexpr int output_port(std::string_view signal) noexcept {
  if (signal == "drive_correction") return 0;
  for (int k = 0; k < kCommandPerTable; ++k)
    if (signal == kCommandNames[k]) return 1 + k;
  return -1;
}

class Compensator {
 public:
  virtual ~Compensator() = default;
  Compensator(const Compensator&) = delete;
  Compensator& operator=(const Compensator&) = delete;

  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  /// Back to the state before the first tick.
  virtual void reset() noexcept = 0;
  /// The ports it writes (a set of CompensatorPort bits): the drive port only, unless it
  /// says otherwise.
  [[nodiscard]] virtual unsigned ports() const noexcept { return kDrivePort; }
  /// One tick of a compensator with the drive port only: write the correction of every
  /// table's drive (it is added to the TVC drive). The default writes zeros: a compensator
  /// overrides this or step_with_command.
  virtual void step(const LoopSignals& in, std::span<double> drive_correction) noexcept {
    (void)in;
    for (double& c : drive_correction) c = 0.0;
  }
  /// One tick of a compensator with the command port (and perhaps the drive port too):
  /// command_correction holds 3 values per table, table-major, added to the table's
  /// reference acceleration, velocity and displacement before TVC's reference gains act on
  /// them (on a black-box table, to the command it takes: lti_table.hpp); drive_correction
  /// as in step(). The default writes no command correction and calls step().
  virtual void step_with_command(const LoopSignals& in, std::span<double> command_correction,
                                 std::span<double> drive_correction) noexcept {
    for (double& c : command_correction) c = 0.0;
    step(in, drive_correction);
  }
  /// Loop signals it reads, by name without the table ("measured_delta_p"), so a loop that
  /// does not measure one can refuse the compensator before a run.
  [[nodiscard]] virtual std::vector<std::string> required_signals() const = 0;
  /// Linear time-invariant compensators: the continuous-time realization, inputs named
  /// "table{i}.{signal}", outputs "table{i}.drive_correction" and, with the command port,
  /// "table{i}.command_acceleration" (_velocity, _displacement). Adaptive ones: nullptr.
  [[nodiscard]] virtual const StateSpace* realization() const noexcept { return nullptr; }
  /// Its discretization at the controller rate, for the same compensators.
  [[nodiscard]] virtual DiscreteRealization discrete_realization() const noexcept { return {}; }
  /// Adaptive compensators with an online identification: its estimates since reset(),
  /// after the ticks run so far. Others: none.
  [[nodiscard]] virtual std::vector<EstimateTrack> estimates() const { return {}; }
  /// Its events since reset() (a fallback), in time order. Most have none.
  [[nodiscard]] virtual std::vector<CompensatorEvent> events() const { return {}; }

 protected:
  Compensator() = default;
};

}  // namespace shakearray
