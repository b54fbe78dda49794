#include "shakearray/experiments/output/figures.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "shakearray/core/resources.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/core/validate.hpp"

extern char** environ;

namespace shakearray {

void run_tool(const std::string& script, const std::vector<std::string>& args) {
  const char* env_python = std::getenv("SHAKEARRAY_PYTHON");
  const std::string python = env_python && *env_python ? env_python : SHAKEARRAY_DEFAULT_PYTHON;
  // -B: no __pycache__ written into the source tree.
  std::vector<std::string> argv_s{python, "-B", (resource_dir("tools") / script).string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  // The script gets the default signal mask, not the one install_interrupt_cleanup() set
  // here, so that an interrupt stops it too.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  const int spawned = posix_spawnp(&pid, python.c_str(), nullptr, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  if (spawned != 0)
    throw std::runtime_error("cannot start '" + python + "' for tools/" + script +
                             " (set SHAKEARRAY_PYTHON to a python3 with matplotlib)");
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("tools/" + script + " failed (see its message above); no figures were written");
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
  if (shown < N) std::filesystem::remove(data);
}

}  // namespace shakearray
