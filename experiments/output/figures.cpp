#include "shakearray/experiments/output/figures.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "shakearray/core/resources.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/core/validate.hpp"

extern char** environ;

namespace shakearray {

namespace {

std::string python_interpreter() {
  const char* env_python = std::getenv("SHAKEARRAY_PYTHON");
  return env_python && *env_python ? env_python : SHAKEARRAY_DEFAULT_PYTHON;
}

// Starts `python -B tools/SCRIPT ARGS...`; with pipes, its stdin and stdout are the
// returned descriptors' other ends (*to_child, *from_child). -B: no __pycache__ written into
// the source tree. The script gets the default signal mask, not the one
// install_interrupt_cleanup() set here, so that an interrupt stops it too.
pid_t spawn_tool(const std::string& script, const std::vector<std::string>& args, int* to_child = nullptr,
                 int* from_child = nullptr) {
  const std::string python = python_interpreter();
  std::vector<std::string> argv_s{python, "-B", (resource_dir("tools") / script).string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  int in[2] = {-1, -1}, out[2] = {-1, -1};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (to_child) {
    if (pipe2(in, O_CLOEXEC) != 0 || pipe2(out, O_CLOEXEC) != 0)
      throw std::runtime_error("cannot make a pipe for tools/" + script);
    posix_spawn_file_actions_adddup2(&actions, in[0], 0);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  }
  pid_t pid = 0;
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  const int spawned = posix_spawnp(&pid, python.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  if (to_child) {
    ::close(in[0]);
    ::close(out[1]);
    if (spawned != 0) {
      ::close(in[1]);
      ::close(out[0]);
    } else {
      *to_child = in[1];
      *from_child = out[0];
    }
  }
  if (spawned != 0)
    throw std::runtime_error("cannot start '" + python + "' for tools/" + script +
                             " (set SHAKEARRAY_PYTHON to a python3 with matplotlib)");
  return pid;
}

std::runtime_error figure_failed(const std::string& script) {
  return std::runtime_error("tools/" + script + " failed (see its message above); no figures were written");
}

// Writes all of `text` to a pipe. SIGPIPE (a worker that died) is held back on this thread
// and taken away again, so that it becomes an error here rather than the end of the process.
bool write_all(int fd, const std::string& text) {
  sigset_t pipe_set, old;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
  std::size_t done = 0;
  bool ok = true;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (!ok) {
    const timespec zero{0, 0};
    while (sigtimedwait(&pipe_set, nullptr, &zero) == SIGPIPE) {
    }
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return ok;
}

std::mutex g_batch_mutex;
FigureBatch* g_batch = nullptr;

}  // namespace

void run_tool(const std::string& script, const std::vector<std::string>& args) {
  if (FigureBatch* b = FigureBatch::active()) {
    b->submit(script, args);
    return;
  }
  const pid_t pid = spawn_tool(script, args);
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) throw figure_failed(script);
}

struct FigureBatch::Worker {
  pid_t pid = -1;
  int to = -1, from = -1;  // its stdin and stdout
};

FigureBatch::FigureBatch(int processes) : processes_(std::max(1, processes)) {
  const std::lock_guard<std::mutex> lock(g_batch_mutex);
  if (g_batch) throw std::logic_error("FigureBatch: one is alive already");
  g_batch = this;
}

FigureBatch::~FigureBatch() {
  abandon();
  const std::lock_guard<std::mutex> lock(g_batch_mutex);
  g_batch = nullptr;
}

FigureBatch* FigureBatch::active() noexcept {
  const std::lock_guard<std::mutex> lock(g_batch_mutex);
  return g_batch;
}

void FigureBatch::start() {
  for (int k = 0; k < processes_; ++k) {
    Worker w;
    w.pid = spawn_tool("figures.py", {}, &w.to, &w.from);
    workers_.push_back(w);
  }
}

void FigureBatch::prepare() {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (workers_.empty()) start();
}

void FigureBatch::submit(const std::string& script, const std::vector<std::string>& args) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (workers_.empty()) start();
  nlohmann::json job = nlohmann::json::array();
  job.push_back(script);
  for (const auto& a : args) job.push_back(a);
  Worker& w = workers_[next_++ % workers_.size()];
  if (!write_all(w.to, job.dump() + "\n")) throw figure_failed(script);  // the worker is gone
}

void FigureBatch::finish() {
  const std::lock_guard<std::mutex> lock(mutex_);
  // Every worker's end of input, then its answer: nothing, or "failed INDEX SCRIPT".
  std::string failed;
  for (Worker& w : workers_) {
    ::close(w.to);
    std::string answer;
    char buf[256];
    for (ssize_t n; (n = ::read(w.from, buf, sizeof buf)) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      answer.append(buf, static_cast<std::size_t>(n));
    }
    ::close(w.from);
    int status = 0;
    const bool ok = waitpid(w.pid, &status, 0) >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!ok && failed.empty()) {
      std::istringstream in(answer);
      std::string word, script = "figures.py";
      in >> word;
      if (word == "failed") in >> word >> script;
      failed = script;
    }
  }
  forget_workers();
  if (!failed.empty()) throw figure_failed(failed);
}

void FigureBatch::abandon() noexcept {
  for (Worker& w : workers_) {
    ::close(w.to);
    ::close(w.from);
    ::kill(w.pid, SIGTERM);
    int status = 0;
    while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  forget_workers();
}

void FigureBatch::forget_workers() noexcept {
  workers_.clear();
  next_ = 0;
  for (const auto& p : remove_) {
    std::error_code ec;
    std::filesystem::remove(p, ec);
  }
  remove_.clear();
}

void remove_after_figures(const std::filesystem::path& path) {
  FigureBatch* b = FigureBatch::active();
  if (b && !b->workers_.empty()) {
    b->remove_.push_back(path);
    return;
  }
  std::filesystem::remove(path);
}

void prepare_figures() {
  if (FigureBatch* b = FigureBatch::active()) b->prepare();
}

void finish_figures() {
  if (FigureBatch* b = FigureBatch::active()) b->finish();
}

void abandon_figures() noexcept {
  if (FigureBatch* b = FigureBatch::active()) b->abandon();
}

BodeFigure paper_bode(std::filesystem::path csv, std::filesystem::path png, std::string title, bool is_h11,
                      double h12_floor_db) {
  BodeFigure b;
  b.csv = std::move(csv);
  b.png = std::move(png);
  b.title = std::move(title);
  b.f_min_hz = 0.1;
  b.f_max_hz = 100.0;
  b.band_lo_hz = 0.4;
  b.band_hi_hz = 50.0;
  b.mag_min_db = is_h11 ? -20.0 : h12_floor_db;
  b.mag_max_db = is_h11 ? 10.0 : 15.0;
  return b;
}

void draw_bode(const BodeFigure& fig) {
  // "--flag=value" keeps argparse from reading a negative value as an option.
  auto range = [](const char* flag, double lo, double hi) {
    return std::string(flag) + "=" + check::format_value(lo) + "," + check::format_value(hi);
  };
  std::vector<std::string> args{"--csv=" + fig.csv.string(), "--out=" + fig.png.string(), "--title=" + fig.title,
                                range("--xlim", fig.f_min_hz, fig.f_max_hz)};
  if (fig.band_hi_hz > fig.band_lo_hz) args.push_back(range("--band", fig.band_lo_hz, fig.band_hi_hz));
  if (fig.mag_max_db > fig.mag_min_db) args.push_back(range("--ylim", fig.mag_min_db, fig.mag_max_db));
  for (const auto& c : fig.curves) args.push_back("--curve=" + c.column_prefix + "=" + c.label);
  run_tool("bode.py", args);
}

}  // namespace shakearray

namespace shakearray {

void draw_lines(const LineFigure& fig) {
  std::vector<std::string> args{"--csv=" + fig.csv.string(), "--out=" + fig.png.string(), "--x=" + fig.x_column,
                                "--xlabel=" + fig.x_label, "--title=" + fig.title};
  for (const auto& s : fig.series)
    args.push_back("--series=" + std::to_string(s.panel) + ":" + s.column + "=" + s.label);
  for (std::size_t p = 0; p < fig.panel_labels.size(); ++p)
    args.push_back("--ylabel=" + std::to_string(p) + "=" + fig.panel_labels[p]);
  if (fig.log_x) args.push_back("--logx");
  if (fig.log_y) args.push_back("--logy");
  if (fig.x_max > fig.x_min)
    args.push_back("--xlim=" + check::format_value(fig.x_min) + "," + check::format_value(fig.x_max));
  run_tool("lines.py", args);
}

void draw_loop_bodes(const std::filesystem::path& dir, const std::filesystem::path& csv, const std::vector<double>& f_hz,
                     const std::vector<ComplexColumn>& cols, int n_tables, const std::string& loop, double f_min_hz,
                     double f_max_hz) {
  const int N = n_tables;
  const int shown = std::min(N, kMaxFigureTables);
  std::filesystem::path data = csv;
  if (shown < N) {
    std::vector<ComplexColumn> few;
    for (int i = 0; i < shown; ++i)
      for (int j = 0; j < shown; ++j) few.push_back(cols[static_cast<std::size_t>(i * N + j)]);
    data = dir / "bode_data.csv";
    write_complex_csv(data, f_hz, few);
  }
  for (int j = 0; j < shown; ++j) {
    BodeFigure fig;
    fig.csv = data;
    fig.png = dir / ("bode_reference" + std::to_string(j + 1) + ".png");
    fig.title = loop + " loop: acceleration of each table per reference acceleration of table " + std::to_string(j + 1) +
                (shown < N ? " (tables 1-" + std::to_string(shown) + " of " + std::to_string(N) + ")" : "");
    fig.f_min_hz = f_min_hz;
    fig.f_max_hz = f_max_hz;
    fig.band_lo_hz = 0.4;
    fig.band_hi_hz = 50.0;
    for (int i = 0; i < shown; ++i) {
      const std::string h = "H" + std::to_string(i + 1) + std::to_string(j + 1);
      fig.curves.push_back({h, h + " (table " + std::to_string(i + 1) + ")"});
    }
    draw_bode(fig);
  }
  if (shown < N) remove_after_figures(data);
}

}  // namespace shakearray
