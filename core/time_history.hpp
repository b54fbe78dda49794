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

/// Receives a run's rows as the run produces them, in blocks, so that a long run need not
/// be held in memory: a CSV writer, the metrics (metrics.hpp), a TimeHistory.
class RunSink {
 public:
  virtual ~RunSink() = default;
  /// Before the first row: the channel names, the rate and the table count, and how many
  /// rows the run will produce at most (it may stop early).
  virtual void begin(const std::vector<std::string>& channels, double fs_hz, int n_tables, std::size_t max_rows) = 0;
  /// `n_rows` consecutive rows, row-major, channels.size() values each.
  virtual void write(const double* rows, std::size_t n_rows) = 0;
  /// After the last row.
  virtual void end() {}
};

/// Keeps every row: the TimeHistory is sized to max_rows at begin.
class TimeHistorySink final : public RunSink {
 public:
  explicit TimeHistorySink(TimeHistory* log) : log_(log) {}
  void begin(const std::vector<std::string>& channels, double fs_hz, int n_tables, std::size_t max_rows) override;
  void write(const double* rows, std::size_t n_rows) override;

 private:
  TimeHistory* log_;
};

/// Receives a run's rows and keeps none: for a run whose metrics are all that is wanted
/// (run_simulation computes them as the rows come).
class DiscardSink final : public RunSink {
 public:
  void begin(const std::vector<std::string>&, double, int, std::size_t) override {}
  void write(const double*, std::size_t) override {}
};

/// Passes every call on to each of several sinks, in order.
class TeeSink final : public RunSink {
 public:
  explicit TeeSink(std::vector<RunSink*> sinks) : sinks_(std::move(sinks)) {}
  void begin(const std::vector<std::string>& channels, double fs_hz, int n_tables, std::size_t max_rows) override {
    for (RunSink* s : sinks_) s->begin(channels, fs_hz, n_tables, max_rows);
  }
  void write(const double* rows, std::size_t n_rows) override {
    for (RunSink* s : sinks_) s->write(rows, n_rows);
  }
  void end() override {
    for (RunSink* s : sinks_) s->end();
  }

 private:
  std::vector<RunSink*> sinks_;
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
