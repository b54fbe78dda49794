#include "shakearray/core/time_history.hpp"

#include <stdexcept>

namespace shakearray {

std::string channel_name(int table, Channel c) {
  static const char* names[] = {"reference_acceleration_m_s2",
                                "reference_displacement_m",
                                "displacement_m",
                                "velocity_m_s",
                                "acceleration_m_s2",
                                "measured_acceleration_m_s2",
                                "drive",
                                "force_n",
                                "delta_p_pa"};
  return "table" + std::to_string(table + 1) + "." + names[static_cast<int>(c)];
}

Eigen::Index TimeHistory::column(const std::string& name) const {
  for (std::size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == name) return static_cast<Eigen::Index>(i);
  throw std::out_of_range("time history has no channel '" + name + "'");
}

std::vector<double> TimeHistory::channel(const std::string& name) const {
  const Eigen::Index c = column(name);
  std::vector<double> v(samples);
  for (std::size_t k = 0; k < samples; ++k) v[k] = data(static_cast<Eigen::Index>(k), c);
  return v;
}

}  // namespace shakearray
