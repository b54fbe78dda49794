#pragma once
// Figures are drawn by the matplotlib scripts in tools/, run as child processes.
// The interpreter is $SHAKEARRAY_PYTHON, else the python3 chosen at configure time
// (CMake cache SHAKEARRAY_PYTHON, /usr/bin/python3 by default).

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace shakearray {

/// One curve of a Bode figure: the CSV columns PREFIX_re and PREFIX_im, and its legend.
struct BodeCurve {
  std::string column_prefix;
  std::string label;
};

/// Figures of a run or a frequency response show at most this many tables (a panel or a
/// curve each); the CSVs hold them all.
inline constexpr int kMaxFigureTables = 8;

struct ComplexColumn;  // output.hpp

struct BodeFigure {
  std::filesystem::path csv;  // columns f_hz, PREFIX_re, PREFIX_im, ...
  std::filesystem::path png;
  std::string title;
  std::vector<BodeCurve> curves;
  double f_min_hz = 0.1, f_max_hz = 200.0;
  double band_lo_hz = 0.0, band_hi_hz = 0.0;  // shaded band (paper's 0.4-50 Hz); none if equal
  double mag_min_db = 0.0, mag_max_db = 0.0;  // y-limits of the magnitude; automatic if equal
};

/// Draws the figure; throws std::runtime_error if the script fails (its message included).
void draw_bode(const BodeFigure& fig);

/// The loop's Bode figures into `dir`, one per reference with a curve per table, from the
/// frequency-response CSV `csv` whose columns are H{i}{j} (`cols`, N x N in row order):
/// bode_reference{j}.png. For a large array, tables 1 to kMaxFigureTables only, drawn from
/// a CSV of just those columns (removed once drawn). `loop` names the loop in the titles.
void draw_loop_bodes(const std::filesystem::path& dir, const std::filesystem::path& csv, const std::vector<double>& f_hz,
                     const std::vector<ComplexColumn>& cols, int n_tables, const std::string& loop,
                     double f_min_hz, double f_max_hz);

/// The report's Bode layout: 0.1-100 Hz, the paper's 0.4-50 Hz band shaded, and the
/// magnitude axis of H11 (-20 to 10 dB) or of H12 (h12_floor_db to 15 dB).
[[nodiscard]] BodeFigure paper_bode(std::filesystem::path csv, std::filesystem::path png, std::string title,
                                    bool is_h11, double h12_floor_db);

/// Runs tools/SCRIPT with arguments; throws std::runtime_error naming the script on failure.
/// While a FigureBatch is alive, hands the figure to it instead (drawn later; a failure is
/// thrown by FigureBatch::finish()).
void run_tool(const std::string& script, const std::vector<std::string>& args);

/// A command's figures drawn by a few long-lived Python processes (tools/figures.py) as the
/// command asks for them, beside its computation, instead of one Python process per figure
/// (each of which imports matplotlib again: about 0.5 s). At most one is alive at a time
/// (the command line makes one per command); run_tool hands it every figure, round-robin.
/// The processes start with the first figure, so a run without figures starts none.
///
/// finish() waits for every figure and throws as run_tool does if one failed;
/// StagedOutput::commit() calls it, so that a result folder never appears without its
/// figures, and an uncommitted StagedOutput stops the processes (abandon()) before it
/// removes its staging folder, so that no figure is written into a folder being removed.
class FigureBatch {
 public:
  explicit FigureBatch(int processes = 2);
  ~FigureBatch();  // abandon()
  FigureBatch(const FigureBatch&) = delete;
  FigureBatch& operator=(const FigureBatch&) = delete;

  void submit(const std::string& script, const std::vector<std::string>& args);
  /// Starts the processes now, so that Python and matplotlib load while the command
  /// computes (for a command that will draw).
  void prepare();
  /// Waits for the figures submitted so far; throws std::runtime_error naming the first
  /// script that failed. The batch can take more figures afterwards (new processes).
  void finish();
  /// Stops the processes without waiting for their figures.
  void abandon() noexcept;
  /// The batch alive, or nullptr.
  [[nodiscard]] static FigureBatch* active() noexcept;

 private:
  // After the processes have ended: none left, and the files kept for them removed.
  void forget_workers() noexcept;
  struct Worker;
  void start();
  int processes_;
  std::vector<Worker> workers_;
  std::vector<std::filesystem::path> remove_;  // to remove once the figures are drawn
  std::size_t next_ = 0;
  std::mutex mutex_;  // submit() from any thread
  friend void remove_after_figures(const std::filesystem::path& path);
};

/// Removes `path` (a figure's data file) once the figures submitted so far are drawn: at the
/// active batch's finish() or abandon(), or now if no batch is alive.
void remove_after_figures(const std::filesystem::path& path);
/// The active batch's prepare(), finish() or abandon(), if a batch is alive.
void prepare_figures();
void finish_figures();
void abandon_figures() noexcept;

}  // namespace shakearray

namespace shakearray {

/// A stacked line figure drawn by tools/lines.py.
struct LineFigure {
  std::filesystem::path csv, png;
  std::string x_column, x_label, title;
  struct Series {
    int panel = 0;
    std::string column, label;
  };
  std::vector<Series> series;
  std::vector<std::string> panel_labels;  // y label of panel 0, 1, ...
  bool log_x = false, log_y = false;
  double x_min = 0.0, x_max = 0.0;  // automatic if equal
};
void draw_lines(const LineFigure& fig);

}  // namespace shakearray
