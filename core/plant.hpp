#pragma once
// The open-loop plant of N tables and one specimen, as one state space.
//
// Inputs (N):  table{i}.valve_drive [1]   (normalized u_v, 1 = full opening)
//
// States, per table i (9 each, table-major, in this order):
//   x [m], v [m/s], p_L [Pa], x_v [1], x_v' [1/s], x_s [m], x_s' [m/s], p_s [Pa], p_s' [Pa/s]
// then per interior specimen DOF j: q_j [m], and after all q_j: q_j' [m/s].
//
//   x' = v
//   M_T v' = A_p p_L + sum of specimen forces on the boundary DOFs attached to table i
//   (V / 4 beta) p_L' = k_q x_v - K_ce p_L - A_p v                 (eqs. 2-3)
//   x_v'' = w_v^2 (u_v - x_v) - 2 z_v w_v x_v'                      (servo-valve)
//   x_s'' = w_s^2 (x - x_s) - 2 z_s w_s x_s'                        (sensor, on displacement)
//   p_s'' = w_s^2 (p_L - p_s) - 2 z_s w_s p_s'                      (delta-P sensor, same dynamics)
//   M q'' + C_ii q' + K_ii q + C_ib x_b' + K_ib x_b = 0              (specimen, see specimen.hpp)
//
// The sensor filters the displacement, so the measured displacement, velocity and
// acceleration are G_sen x, G_sen v and G_sen a exactly, consistent with each other. The
// differential-pressure sensor has the same second-order dynamics; the measured actuator
// force is A_p p_s (a load cell would see the same force through the same dynamics).
//
// Outputs, per table i (kOutputsPerTable each, table-major, order of PlantOutput), then
// per specimen DOF j: specimen.{name}.displacement [m]. No output feeds through (D = 0).
//
// Tables given as a linear model (ModelParams::lti, lti_table.hpp): inputs table{i}.command
// [m, or m/s^2 for an acceleration command]; states the model's (with, in the continuous
// view, each table's Pade delay in front), then the specimen's q and q'. The outputs keep
// the layout above: measured = true motion (the model is of what the lab measures), the
// velocity and acceleration the model's derivatives (the acceleration feeds through from
// the command where the displacement falls as 1/s^2 only), actuator and measured force the
// force the table applies to the specimen, delta-P zero.

#include <Eigen/Dense>

#include "shakearray/core/model.hpp"
#include "shakearray/core/state_space.hpp"
#include "shakearray/core/zoh_step.hpp"

namespace shakearray {

enum class PlantState : int {
  kDisplacement,
  kVelocity,
  kDeltaP,
  kSpool,
  kSpoolRate,
  kSensor,
  kSensorRate,
  kPressureSensor,
  kPressureSensorRate,
  kCount
};
inline constexpr int kStatesPerTable = static_cast<int>(PlantState::kCount);

enum class PlantOutput : int {
  kMeasuredDisplacement,  // G_sen x [m]
  kMeasuredVelocity,      // G_sen v [m/s]
  kMeasuredAcceleration,  // G_sen a [m/s^2]
  kAcceleration,          // a [m/s^2]
  kDisplacement,          // x [m]
  kVelocity,              // v [m/s]
  kActuatorForce,         // A_p p_L [N]
  kDeltaP,                // p_L [Pa]
  kMeasuredDeltaP,        // G_sen p_L [Pa]
  kMeasuredForce,         // G_sen A_p p_L [N]
  kCount
};
inline constexpr int kOutputsPerTable = static_cast<int>(PlantOutput::kCount);

[[nodiscard]] constexpr Eigen::Index plant_state(int table, PlantState s) noexcept {
  return static_cast<Eigen::Index>(table) * kStatesPerTable + static_cast<int>(s);
}
[[nodiscard]] constexpr Eigen::Index plant_output(int table, PlantOutput o) noexcept {
  return static_cast<Eigen::Index>(table) * kOutputsPerTable + static_cast<int>(o);
}

/// The plant's states in blocks, for zoh_step.hpp: one per table, then the specimen's (a
/// linear table model without its delays: the time view's plant).
[[nodiscard]] std::vector<StateBlock> plant_state_blocks(const ModelParams& params);

/// How a linear table model's command delays enter the plant: as Pade approximants (the
/// continuous views), or not at all (the time view, which delays the commands exactly).
enum class PlantDelay { kPade, kNone };

/// Assembles the plant above. `params` must be valid (ModelParams::validate()).
[[nodiscard]] StateSpace plant_state_space(const ModelParams& params, PlantDelay delay = PlantDelay::kPade);

}  // namespace shakearray
