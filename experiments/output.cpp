#include "shakearray/experiments/output.hpp"

#include <cmath>
#include <cstdio>

#include <unistd.h>
#include <fstream>
#include <stdexcept>

namespace shakearray {

namespace fs = std::filesystem;

StagedOutput::StagedOutput(fs::path target) : target_(std::move(target)) {
  if (target_.empty()) throw std::runtime_error("--out DIR is required");
  if (target_.filename().empty()) target_ = target_.parent_path();
  const fs::path parent = fs::absolute(target_).parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error("cannot create the folder '" + parent.string() + "': " + ec.message());
  if (fs::exists(target_) && !fs::is_directory(target_))
    throw std::runtime_error("--out '" + target_.string() + "' exists and is not a folder");
  staging_ = target_;
  staging_ += ".partial-" + std::to_string(::getpid());
  fs::remove_all(staging_, ec);
  fs::create_directory(staging_, ec);
  if (ec) throw std::runtime_error("cannot create the folder '" + staging_.string() + "': " + ec.message());
}

StagedOutput::~StagedOutput() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedOutput::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_)) {
    old = target_;
    old += ".old-" + std::to_string(::getpid());
    fs::rename(target_, old, ec);
    if (ec) throw std::runtime_error("cannot move the earlier '" + target_.string() + "' aside: " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_);
    throw std::runtime_error("cannot move the result into '" + target_.string() + "': " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
}

void write_complex_csv(const fs::path& path, const std::vector<double>& f, const std::vector<ComplexColumn>& cols) {
  std::string text = "f_hz";
  for (const auto& c : cols) {
    if (c.values.size() != f.size())
      throw std::logic_error("write_complex_csv: column " + c.prefix + " has the wrong length");
    text += "," + c.prefix + "_re," + c.prefix + "_im";
  }
  text += "\n";
  char buf[64];
  for (std::size_t k = 0; k < f.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.10g", f[k]);
    text += buf;
    for (const auto& c : cols) {
      std::snprintf(buf, sizeof buf, ",%.10e,%.10e", c.values[k].real(), c.values[k].imag());
      text += buf;
    }
    text += "\n";
  }
  write_text(path, text);
}

void write_real_csv(const fs::path& path, const std::vector<std::string>& names,
                    const std::vector<std::vector<double>>& cols, std::size_t step) {
  std::string text;
  for (std::size_t c = 0; c < names.size(); ++c) text += (c ? "," : "") + names[c];
  text += "\n";
  char buf[32];
  for (std::size_t k = 0; k < cols[0].size(); k += step) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      std::snprintf(buf, sizeof buf, c ? ",%.7e" : "%.7g", cols[c][k]);
      text += buf;
    }
    text += "\n";
  }
  write_text(path, text);
}

std::string format_number(double v, const char* fmt) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void write_time_history_csv(const std::filesystem::path& path, const TimeHistory& log, int decimation) {
  std::string text = "t_s";
  for (const auto& c : log.channels) text += "," + c;
  text += "\n";
  char buf[32];
  for (std::size_t k = 0; k < log.samples; k += static_cast<std::size_t>(decimation)) {
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(k) / log.fs_hz);
    text += buf;
    for (Eigen::Index c = 0; c < log.data.cols(); ++c) {
      std::snprintf(buf, sizeof buf, ",%.7e", log.data(static_cast<Eigen::Index>(k), c));
      text += buf;
    }
    text += "\n";
  }
  write_text(path, text);
}

nlohmann::json metrics_json(const SimulationRun& run) {
  using nlohmann::json;
  auto tracking = [](const SignalTracking& s, const char* unit) {
    return json{{std::string("rms_error_") + unit, s.rms_error},
                {"nrms_error_percent_J2", s.nrms_error_percent},
                {std::string("peak_error_") + unit, s.peak_error},
                {"normalized_peak_error_percent_J3", s.normalized_peak_error_percent},
                {"time_delay_ms_J1", 1e3 * s.time_delay_s}};
  };
  double pga = 0.0;
  for (double a : run.record.acceleration_m_s2) pga = std::max(pga, std::abs(a));
  json tables = json::array();
  for (std::size_t i = 0; i < run.metrics.tables.size(); ++i) {
    const TableMetrics& m = run.metrics.tables[i];
    tables.push_back({{"table", i + 1},
                      {"acceleration", tracking(m.acceleration, "m_s2")},
                      {"displacement", tracking(m.displacement, "m")},
                      {"fas_error_percent", m.fas_error_percent},
                      {"peak_acceleration_m_s2", m.peak_acceleration_m_s2},
                      {"peak_displacement_m", m.peak_displacement_m},
                      {"peak_drive", m.peak_drive}});
  }
  json sync = json::array();
  for (const SyncMetrics& s : run.metrics.sync)
    sync.push_back({{"tables", {s.table_a + 1, s.table_b + 1}},
                    {"acceleration_rms_m_s2", s.acceleration_rms_m_s2},
                    {"acceleration_percent", s.acceleration_percent},
                    {"displacement_rms_m", s.displacement_rms_m},
                    {"displacement_percent", s.displacement_percent}});
  const Reference& r = run.reference;
  return {
      {"status", to_string(run.report.status)},
      {"message", run.report.message},
      {"samples", run.report.samples},
      {"stopped_at_s", run.report.stopped_at_s >= 0.0 ? json(run.report.stopped_at_s) : json(nullptr)},
      {"saturated_samples", run.report.saturated_samples},
      {"record",
       {{"source", run.record.source},
        {"format", run.record.format},
        {"dt_s", run.record.dt_s},
        {"samples", run.record.acceleration_m_s2.size()},
        {"duration_s", run.record.duration_s()},
        {"pga_m_s2", pga}}},
      {"reference",
       {{"fs_hz", r.fs_hz},
        {"samples", r.size()},
        {"duration_s", r.duration_s()},
        {"peak_acceleration_m_s2", r.peak_acceleration_m_s2()},
        {"peak_velocity_m_s", r.peak_velocity_m_s()},
        {"peak_displacement_m", r.peak_displacement_m()}}},
      {"fas_band_hz", {run.metrics.band_lo_hz, run.metrics.band_hi_hz}},
      {"tables", tables},
      {"synchronization", sync},
      {"definitions",
       "core/metrics.hpp: J1 delay by cross-correlation (x lags r if > 0), J2 normalized RMS, J3 "
       "normalized peak error; achieved = true table motion, reference = the consistent a, v, d fed to TVC"},
  };
}

}  // namespace shakearray
