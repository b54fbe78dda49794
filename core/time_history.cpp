#include "shakearray/core/time_history.hpp"

#include <algorithm>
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

void TimeHistorySink::begin(const std::vector<std::string>& channels, double fs_hz, int n_tables,
                            std::size_t max_rows) {
  log_->fs_hz = fs_hz;
  log_->n_tables = n_tables;
  log_->channels = channels;
  if (log_->data.rows() != static_cast<Eigen::Index>(max_rows) ||
      log_->data.cols() != static_cast<Eigen::Index>(channels.size()))
    log_->data.resize(static_cast<Eigen::Index>(max_rows), static_cast<Eigen::Index>(channels.size()));
  log_->samples = 0;
}

void TimeHistorySink::write(const double* rows, std::size_t n_rows) {
  const std::size_t width = log_->channels.size();
  if (log_->samples + n_rows > static_cast<std::size_t>(log_->data.rows()))
    throw std::logic_error("TimeHistorySink: more rows than announced");
  std::copy(rows, rows + n_rows * width, log_->data.data() + log_->samples * width);
  log_->samples += n_rows;
}

}  // namespace shakearray
