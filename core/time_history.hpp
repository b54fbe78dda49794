#pragma once
// What a time-view run logs: one row per controller tick, per table the channels of
// Channel, named "table{i}.{channel}" with the unit as suffix (channel_name()).

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace shakearray {

/// Logged signals, one row per tick; column c of table i is channel_name(i, Channel(c)).
struct TimeHistory {
  double fs_hz = 0.0;
  int n_tables = 0;
  std::vector<std::string> channels;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> data;
  std::size_t samples = 0;
  [[nodiscard]] Eigen::Index column(const std::string& name) const;
  /// One channel, the first `samples` rows.
  [[nodiscard]] std::vector<double> channel(const std::string& name) const;
};

/// Per table, in this order. The reference is what the table is asked to follow (the
/// consistent a_r, d_r fed to TVC; the paper's "command signal").
enum class Channel : int {
  kReferenceAcceleration,  // reference_acceleration_m_s2
  kReferenceDisplacement,  // reference_displacement_m
  kDisplacement,           // displacement_m, the true table motion
  kVelocity,               // velocity_m_s
  kAcceleration,           // acceleration_m_s2
  kMeasuredAcceleration,   // measured_acceleration_m_s2, through the sensor (and noise, ADC)
  kDrive,                  // drive, the valve drive applied (after saturation and delay) [1]
  kActuatorForce,          // force_n, A_p p_L
  kDeltaP,                 // delta_p_pa
  kCount
};
inline constexpr int kChannelsPerTable = static_cast<int>(Channel::kCount);
[[nodiscard]] std::string channel_name(int table, Channel c);

}  // namespace shakearray
