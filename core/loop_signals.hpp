#pragma once
// The per-table signal layout of the loop, built in one place for the time view
// (Simulator::tick), the digital loop's frequency view (Simulator::digital_frf) and the
// continuous loop (build_closed_loop).
//
// Two vectors carry everything the controller sees at one tick:
//   r  (3N)  the references per table: a_r [m/s^2], v_r [m/s], d_r [m]
//   m  (5N)  the measurements per table, in kMeasuredSignals order: x_m [m], v_m [m/s],
//            a_m [m/s^2], p_m [Pa], F_m [N]; the plant outputs measured_outputs of plant.hpp
// The TVC drive (tvc.hpp) and every compensator input (LoopSignals::values, table-major,
// compensator.hpp) are linear in them:
//   u_tvc  = tvc_reference r - tvc_feedback m
//   values = from_reference r + from_measurement m    (the kTvcDrive rows hold u_tvc)

#include <Eigen/Dense>
#include <vector>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/table_params.hpp"
#include "shakearray/core/plant.hpp"

namespace shakearray {

inline constexpr LoopSignal kMeasuredSignals[] = {LoopSignal::kMeasuredDisplacement, LoopSignal::kMeasuredVelocity,
                                                  LoopSignal::kMeasuredAcceleration, LoopSignal::kMeasuredDeltaP,
                                                  LoopSignal::kMeasuredForce};
inline constexpr int kMeasurementsPerTable = static_cast<int>(std::size(kMeasuredSignals));
inline constexpr int kReferencesPerTable = 3;

/// Index in r of table i's a_r (k = 0), v_r (1), d_r (2).
[[nodiscard]] constexpr Eigen::Index reference_index(int table, int k) noexcept {
  return static_cast<Eigen::Index>(kReferencesPerTable * table + k);
}
/// Index in m of table i's measured signal `s` (one of kMeasuredSignals).
[[nodiscard]] constexpr Eigen::Index measurement_index(int table, LoopSignal s) noexcept {
  int k = 0;
  while (k < kMeasurementsPerTable && kMeasuredSignals[k] != s) ++k;
  return static_cast<Eigen::Index>(kMeasurementsPerTable * table + k);
}

struct LoopSignalLayout {
  int n_tables = 0;
  std::vector<Eigen::Index> measured_outputs;  // 5N plant output indices: m = C(measured_outputs, :) x
  Eigen::MatrixXd tvc_reference;               // N x 3N
  Eigen::MatrixXd tvc_feedback;                // N x 5N
  Eigen::MatrixXd from_reference;              // (N kLoopSignalsPerTable) x 3N
  Eigen::MatrixXd from_measurement;            // (N kLoopSignalsPerTable) x 5N
  /// The rows of the plant's C that give m.
  [[nodiscard]] Eigen::MatrixXd measurement_matrix(const StateSpace& plant) const;
};

/// The layout of `n_tables` tables under TVC `gains`; a compensator's measured
/// acceleration reads (1 - errors.acceleration) a_m, its delta-P and force (1 - errors.force)
/// times theirs (ModelParams::compensator_sensor_errors). TVC's own feedback reads m exact.
[[nodiscard]] LoopSignalLayout loop_signal_layout(int n_tables, const TvcGains& gains,
                                                  const CompensatorSensorErrors& errors = {});

}  // namespace shakearray
