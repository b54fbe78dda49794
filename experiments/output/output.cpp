#include "shakearray/experiments/output/output.hpp"

#include "shakearray/experiments/output/figures.hpp"

#include <cmath>
#include <cstdio>

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "shakearray/version.hpp"

namespace shakearray {

namespace fs = std::filesystem;

namespace {

// The staging folders of this process, removed by the interrupt handler thread.
std::mutex g_staging_mutex;
std::set<fs::path> g_staging;
std::set<fs::path> g_resumable;  // folders written in place, kept as they are (a suite's)

bool has_marker(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kOutputMarker, ec);
}

bool process_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH); }

// Owner write permission on everything below `dir` (and itself), so that an earlier
// result made read-only can be removed.
void make_writable(const fs::path& dir) {
  std::error_code ec;
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    fs::permissions(it->path(),
                    fs::perms::owner_read | fs::perms::owner_write |
                        (it->is_directory(ec) ? fs::perms::owner_exec : fs::perms::none),
                    fs::perm_options::add, ec);
}

// Removes a folder ShakeArray wrote (it holds the marker); anything else is left alone.
bool remove_own(const fs::path& dir) {
  if (!has_marker(dir)) return false;
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (ec) {
    make_writable(dir);
    ec.clear();
    fs::remove_all(dir, ec);
  }
  return !ec;
}

// A staging folder TARGET.partial-PID that holds a time history written as it went
// (kProgressFile): renamed TARGET.interrupted-PID and kept, with its data up to where the
// progress file says. False if it holds none (or the name is taken).
bool keep_interrupted(const fs::path& staging) {
  std::error_code ec;
  if (!has_marker(staging) || !fs::is_regular_file(staging / kProgressFile, ec)) return false;
  const std::string name = staging.filename().string();
  const std::size_t at = name.rfind(".partial-");
  if (at == std::string::npos) return false;
  fs::path kept = staging.parent_path() / (name.substr(0, at) + ".interrupted-" + name.substr(at + 9));
  if (fs::exists(kept, ec)) return false;
  fs::rename(staging, kept, ec);
  return !ec;
}

// TARGET.partial-PID and TARGET.old-PID left by runs that died (killed, or a power cut):
// removed if their process is gone and they hold the marker; a partial folder with a time
// history written as it went is kept as TARGET.interrupted-PID instead (keep_interrupted).
void remove_leftovers(const fs::path& target) {
  std::error_code ec;
  const fs::path parent = fs::absolute(target).parent_path();
  const std::string stem = target.filename().string();
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string name = e.path().filename().string();
    for (const char* kind : {".partial-", ".old-"}) {
      const std::string prefix = stem + kind;
      if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string digits = name.substr(prefix.size());
      if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 10) continue;
      if (process_alive(std::stol(digits))) continue;
      if (std::string(kind) == ".partial-" && keep_interrupted(e.path())) {
        std::fprintf(stderr, "shakearray: note: a run to '%s' was killed while writing; what it wrote is kept in '%s.interrupted-%s' (%s says where its data ends)\n",
                     target.string().c_str(), target.string().c_str(), digits.c_str(), kProgressFile);
        continue;
      }
      remove_own(e.path());
    }
  }
}

}  // namespace

void check_output_target(const fs::path& target) {
  if (target.empty()) throw std::runtime_error("--out needs a folder name, not an empty one");
  std::error_code ec;
  // Where the result will be created: the nearest folder above it that exists must be a
  // folder this process can write in (found now, not after the work).
  fs::path above = fs::absolute(target, ec).parent_path();
  while (!above.empty() && !fs::exists(fs::symlink_status(above, ec)) && above != above.root_path()) above = above.parent_path();
  if (!above.empty() && fs::exists(above, ec)) {
    if (!fs::is_directory(above, ec))
      throw std::runtime_error("--out '" + target.string() + "': '" + above.string() + "' is a file, not a folder");
    if (::access(above.c_str(), W_OK | X_OK) != 0)
      throw std::runtime_error("--out '" + target.string() + "': the folder '" + above.string() +
                               "' cannot be written (" + std::strerror(errno) + ")");
  }
  const fs::file_status st = fs::symlink_status(target, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(fs::status(target, ec)))
    throw std::runtime_error("--out '" + target.string() + "' exists and is not a folder");
  if (!has_marker(target))
    throw std::runtime_error("--out '" + target.string() + "' is a folder ShakeArray did not write (it has no " +
                             std::string(kOutputMarker) +
                             " file); ShakeArray replaces only its own results: "
                             "choose another folder, or empty this one yourself");
}

StagedOutput::StagedOutput(fs::path target) : target_(std::move(target)) {
  if (!target_.empty() && target_.filename().empty()) target_ = target_.parent_path();
  check_output_target(target_);
  const fs::path parent = fs::absolute(target_).parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw std::runtime_error("cannot create the folder '" + parent.string() + "': " + ec.message());
  remove_leftovers(target_);
  staging_ = target_;
  staging_ += ".partial-" + std::to_string(::getpid());
  if (fs::exists(staging_, ec) && !remove_own(staging_))
    throw std::runtime_error("'" + staging_.string() + "' is in the way and is not ShakeArray's");
  {
    const std::lock_guard<std::mutex> lock(g_staging_mutex);
    fs::create_directory(staging_, ec);
    if (!ec) g_staging.insert(staging_);
  }
  if (ec) throw std::runtime_error("cannot create the folder '" + staging_.string() + "': " + ec.message());
  write_text(staging_ / kOutputMarker, std::string("written by shakearray ") + version() +
                                           "; ShakeArray replaces a folder only if it holds this file\n");
}

StagedOutput::~StagedOutput() {
  if (!committed_) abandon_figures();  // no figure written into a folder being removed
  const std::lock_guard<std::mutex> lock(g_staging_mutex);
  g_staging.erase(staging_);
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedOutput::retarget(fs::path target) {
  check_output_target(target);
  target_ = std::move(target);
}

void StagedOutput::commit() {
  finish_figures();  // the figures drawn beside the computation are all in, or this throws
  check_output_target(target_);  // still ours, or still absent
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_)) {
    old = target_;
    old += ".old-" + std::to_string(::getpid());
    fs::rename(target_, old, ec);
    if (ec) throw std::runtime_error("cannot move the earlier '" + target_.string() + "' aside: " + ec.message());
  }
  {
    const std::lock_guard<std::mutex> lock(g_staging_mutex);
    fs::rename(staging_, target_, ec);
    if (!ec) g_staging.erase(staging_);
  }
  if (ec) {
    if (!old.empty()) fs::rename(old, target_, ec);
    throw std::runtime_error("cannot move the result into '" + target_.string() + "': " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) remove_own(old);
}

void install_interrupt_cleanup() {
  sigset_t set;
  sigemptyset(&set);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&set, sig);
  if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) return;
  std::thread([set] {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) return;
    {
      const std::lock_guard<std::mutex> lock(g_staging_mutex);
      std::string kept;
      for (const fs::path& p : g_staging) {
        if (keep_interrupted(p)) {
          const std::string name = p.string();
          kept += (kept.empty() ? "" : ", ") + name.substr(0, name.rfind(".partial-")) + ".interrupted-" +
                  std::to_string(::getpid());
          continue;
        }
        std::error_code ec;
        for (int attempt = 0; attempt < 3 && fs::exists(p, ec); ++attempt) fs::remove_all(p, ec);
      }
      std::string resumable;
      for (const fs::path& p : g_resumable) resumable += (resumable.empty() ? "" : ", ") + p.string();
      if (!resumable.empty())
        std::fprintf(stderr, "shakearray: interrupted; the rows completed so far are kept in %s, and the same command "
                             "resumes from them\n", resumable.c_str());
      else if (!kept.empty())
        std::fprintf(stderr, "shakearray: interrupted; the time history written so far is kept in %s (%s says where its data ends)\n",
                     kept.c_str(), kProgressFile);
      else if (!g_staging.empty())
        std::fprintf(stderr, "shakearray: interrupted; the unfinished output was removed\n");
      else
        std::fprintf(stderr, "shakearray: interrupted before any output was written\n");
    }
    std::_Exit(128 + sig);
  }).detach();
}

ResumableFolder::ResumableFolder(fs::path dir) : dir_(std::move(dir)) {
  const std::lock_guard<std::mutex> lock(g_staging_mutex);
  g_resumable.insert(dir_);
}

ResumableFolder::~ResumableFolder() {
  const std::lock_guard<std::mutex> lock(g_staging_mutex);
  g_resumable.erase(dir_);
}

OutsideFile::OutsideFile(fs::path path) : given_(std::move(path)), place_(given_) {
  std::error_code ec;
  // A symlink (or a chain of them): the file it names is the place.
  for (int hops = 0; fs::is_symlink(fs::symlink_status(place_, ec)); ++hops) {
    if (hops == 40) throw std::runtime_error("'" + given_.string() + "' is a loop of symbolic links");
    const fs::path to = fs::read_symlink(place_, ec);
    if (ec) throw std::runtime_error("cannot read the symbolic link '" + place_.string() + "'");
    place_ = to.is_absolute() ? to : place_.parent_path() / to;
  }
  const fs::file_status st = fs::status(place_, ec);
  if (fs::is_directory(st)) throw std::runtime_error("'" + given_.string() + "' is a folder, not a file");
  through_ = fs::exists(st) && !fs::is_regular_file(st);
  const fs::path folder = place_.parent_path().empty() ? fs::path(".") : place_.parent_path();
  if (!fs::is_directory(folder, ec))
    throw std::runtime_error("cannot write '" + given_.string() + "': its folder '" + folder.string() + "' does not exist");
  if (!through_ && ::access(folder.c_str(), W_OK) != 0)
    throw std::runtime_error("cannot write '" + given_.string() + "': its folder '" + folder.string() + "' is not writable");
  if (through_ && ::access(place_.c_str(), W_OK) != 0)
    throw std::runtime_error("cannot write '" + given_.string() + "': it is not writable");
}

OutsideFile::~OutsideFile() {
  std::error_code ec;
  if (!staged_.empty()) fs::remove(staged_, ec);
}

void OutsideFile::stage(const std::string& text) {
  if (through_) {
    text_ = text;
    return;
  }
  staged_ = place_;
  staged_ += ".partial-" + std::to_string(::getpid());
  write_text(staged_, text);
}

void OutsideFile::commit() {
  if (through_) {
    write_text(place_, text_);
    return;
  }
  std::error_code ec;
  fs::rename(staged_, place_, ec);
  if (ec) throw std::runtime_error("cannot write '" + given_.string() + "'");
  staged_.clear();
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read '" + path.string() + "'");
  return text.str();
}

void write_complex_csv(const fs::path& path, const std::vector<double>& f, const std::vector<ComplexColumn>& cols) {
  std::string text = "f_hz";
  for (const auto& c : cols) {
    if (c.values.size() != f.size())
      throw std::logic_error("write_complex_csv: column " + c.prefix + " has the wrong length");
    text += "," + c.prefix + "_re," + c.prefix + "_im";
  }
  text += "\n";
  // The shortest text that reads back to the same double (std::to_chars), several times
  // faster than printf's "%.17g".
  text.reserve(text.size() + f.size() * (2 * cols.size() + 1) * 24);  // 24 characters a value at most
  char buf[32];
  const auto put = [&](double v) { text.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr); };
  for (std::size_t k = 0; k < f.size(); ++k) {
    put(f[k]);
    for (const auto& c : cols) {
      text += ',';
      put(c.values[k].real());
      text += ',';
      put(c.values[k].imag());
    }
    text += '\n';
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

namespace {
// "%.7e" and "%.9g", by std::to_chars (several times faster than printf).
void append_sci(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific, 7);
  out.append(buf, r.ptr);
}
void append_time(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  out.append(buf, r.ptr);
}
}  // namespace

CsvHistorySink::CsvHistorySink(fs::path path, int decimation, fs::path progress)
    : path_(std::move(path)),
      progress_(std::move(progress)),
      decimation_(static_cast<std::size_t>(std::max(1, decimation))) {}

CsvHistorySink::~CsvHistorySink() {
  if (file_) std::fclose(file_);
}

void CsvHistorySink::begin(const std::vector<std::string>& channels, double fs_hz, int, std::size_t) {
  file_ = std::fopen(path_.c_str(), "wb");
  if (!file_) throw std::runtime_error("cannot write '" + path_.string() + "': " + std::strerror(errno));
  width_ = channels.size();
  fs_ = fs_hz;
  row_ = written_rows_ = bytes_ = last_handed_ = 0;
  last_t_ = 0.0;
  // Handed over every (fs - 1024) ticks: with the rows the producer holds back (the
  // simulator's block of 512) never a second of data is pending.
  every_ = static_cast<std::size_t>(std::max(1.0, std::floor(fs_hz) - 1024.0));
  buffer_ = "t_s";
  for (const auto& c : channels) buffer_ += "," + c;
  buffer_ += "\n";
  if (!progress_.empty()) hand_over(false);
}

void CsvHistorySink::write(const double* rows, std::size_t n_rows) {
  for (std::size_t k = 0; k < n_rows; ++k, ++row_) {
    if (row_ % decimation_ != 0) continue;
    last_t_ = static_cast<double>(row_) / fs_;
    append_time(buffer_, last_t_);
    const double* r = rows + k * width_;
    for (std::size_t c = 0; c < width_; ++c) {
      buffer_ += ',';
      append_sci(buffer_, r[c]);
    }
    buffer_ += '\n';
    ++written_rows_;
  }
  if (!progress_.empty() && row_ - last_handed_ >= every_)
    hand_over(false);
  else if (buffer_.size() > (1u << 20))
    flush();
}

void CsvHistorySink::flush() {
  if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size())
    throw std::runtime_error("cannot write '" + path_.string() + "': " + std::strerror(errno));
  bytes_ += buffer_.size();
  buffer_.clear();
}

void CsvHistorySink::hand_over(bool complete) {
  flush();
  if (std::fflush(file_) != 0)
    throw std::runtime_error("cannot write '" + path_.string() + "': " + std::strerror(errno));
  last_handed_ = row_;
  const nlohmann::json j = {{"file", path_.filename().string()},
                            {"complete", complete},
                            {"rows", written_rows_},
                            {"t_end_s", written_rows_ > 0 ? nlohmann::json(last_t_) : nlohmann::json(nullptr)},
                            {"bytes", bytes_},
                            {"samples", row_}};
  fs::path tmp = progress_;
  tmp += ".tmp";
  write_text(tmp, j.dump(2) + "\n");
  std::error_code ec;
  fs::rename(tmp, progress_, ec);
  if (ec) throw std::runtime_error("cannot write '" + progress_.string() + "': " + ec.message());
}

void CsvHistorySink::end() {
  if (!progress_.empty()) hand_over(true);
  flush();
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) throw std::runtime_error("cannot write '" + path_.string() + "': " + std::strerror(errno));
}

void write_time_history_csv(const std::filesystem::path& path, const TimeHistory& log, int decimation) {
  CsvHistorySink sink(path, decimation);
  sink.begin(log.channels, log.fs_hz, log.n_tables, log.samples);
  sink.write(log.data.data(), log.samples);
  sink.end();
}

FigureDataSink::FigureDataSink(fs::path path, std::vector<std::string> columns, std::size_t max_rows)
    : path_(std::move(path)), names_(std::move(columns)), max_rows_(std::max<std::size_t>(max_rows, 2)) {}

void FigureDataSink::begin(const std::vector<std::string>& channels, double fs_hz, int, std::size_t max_rows) {
  width_ = channels.size();
  fs_ = fs_hz;
  row_ = in_bucket_ = 0;
  index_.clear();
  for (const auto& n : names_) {
    const auto it = std::find(channels.begin(), channels.end(), n);
    if (it == channels.end()) throw std::logic_error("FigureDataSink: no channel '" + n + "'");
    index_.push_back(static_cast<std::size_t>(it - channels.begin()));
  }
  step_ = max_rows <= max_rows_ ? 1 : (max_rows + max_rows_ / 2 - 1) / (max_rows_ / 2);
  lo_.assign(index_.size(), 0.0);
  hi_.assign(index_.size(), 0.0);
  text_ = "t_s";
  for (const auto& n : names_) text_ += "," + n;
  text_ += "\n";
}

void FigureDataSink::emit_bucket() {
  const std::size_t first = row_ - in_bucket_;
  for (int pass = 0; pass < (step_ == 1 ? 1 : 2); ++pass) {
    append_time(text_, static_cast<double>(pass == 0 ? first : row_ - 1) / fs_);
    for (std::size_t c = 0; c < index_.size(); ++c) {
      text_ += ',';
      append_sci(text_, pass == 0 ? lo_[c] : hi_[c]);
    }
    text_ += '\n';
  }
  in_bucket_ = 0;
}

void FigureDataSink::write(const double* rows, std::size_t n_rows) {
  for (std::size_t k = 0; k < n_rows; ++k) {
    const double* r = rows + k * width_;
    for (std::size_t c = 0; c < index_.size(); ++c) {
      const double v = r[index_[c]];
      lo_[c] = in_bucket_ == 0 ? v : std::min(lo_[c], v);
      hi_[c] = in_bucket_ == 0 ? v : std::max(hi_[c], v);
    }
    ++row_;
    if (++in_bucket_ == step_) emit_bucket();
  }
}

void FigureDataSink::end() {
  if (in_bucket_ > 0) emit_bucket();
  write_text(path_, text_);
}

void write_estimates_csv(const fs::path& path, const std::vector<EstimateTrack>& tracks) {
  if (tracks.empty() || tracks.front().t_s.empty()) return;
  std::vector<std::string> names{"t_s"};
  std::vector<std::vector<double>> cols{tracks.front().t_s};
  for (const EstimateTrack& t : tracks) {
    names.push_back(t.name);  // the unit is in the name's suffix (_pa, _n_per_m, ...)
    std::vector<double> v = t.value;
    v.resize(cols[0].size(), std::nan(""));
    cols.push_back(std::move(v));
  }
  write_real_csv(path, names, cols, 1);
}

nlohmann::json metrics_json(const SimulationRun& run) {
  using nlohmann::json;
  auto tracking = [](const SignalTracking& s, const char* unit) {
    return json{{std::string("rms_error_") + unit, s.rms_error},
                {"nrms_error_percent_J2", s.nrms_error_percent},
                {std::string("peak_error_") + unit, s.peak_error},
                {"normalized_peak_error_percent_J3", s.normalized_peak_error_percent},
                {"time_delay_ms_J1", s.time_delay_ms}};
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
  const ReferenceSummary& r = run.reference_summary;
  json events = json::array();
  for (const SafetyEvent& e : run.report.events)
    events.push_back({{"kind", std::string(to_string(e.kind))},
                      {"t_s", e.t_s},
                      {"table", e.table},
                      {"name", e.name},
                      {"signal", e.signal},
                      {"value", e.kind == SafetyEvent::Kind::kFault ? json(nullptr) : json(e.value)},
                      {"limit", e.kind == SafetyEvent::Kind::kFault ? json(nullptr) : json(e.limit)},
                      {"detail", e.detail},
                      {"text", e.describe()}});
  return {
      {"status", to_string(run.report.status)},
      {"message", run.report.message},
      {"events", events},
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
        {"samples", r.samples},
        {"duration_s", r.duration_s()},
        {"peak_acceleration_m_s2", r.peak_acceleration_m_s2},
        {"peak_velocity_m_s", r.peak_velocity_m_s},
        {"peak_displacement_m", r.peak_displacement_m}}},
      {"fas_band_hz", {run.metrics.band_lo_hz, run.metrics.band_hi_hz}},
      {"tables", tables},
      {"synchronization", sync},
      {"definitions",
       "core/metrics.hpp: J1 delay by cross-correlation (x lags r if > 0), J2 normalized RMS, J3 "
       "normalized peak error; achieved = true table motion, reference = the consistent a, v, d fed to TVC"},
  };
}

std::vector<ComplexColumn> frf_columns(const std::vector<Eigen::MatrixXcd>& H) {
  std::vector<ComplexColumn> cols;
  const Eigen::Index N = H.empty() ? 0 : H.front().rows();
  for (Eigen::Index i = 0; i < N; ++i)
    for (Eigen::Index j = 0; j < N; ++j) {
      ComplexColumn c{"H" + std::to_string(i + 1) + std::to_string(j + 1), {}};
      for (const Eigen::MatrixXcd& Hk : H) c.values.push_back(Hk(i, j));
      cols.push_back(std::move(c));
    }
  return cols;
}

}  // namespace shakearray
