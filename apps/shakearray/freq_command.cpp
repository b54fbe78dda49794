#include <algorithm>
#include <cmath>
#include <iostream>

#include "commands.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/experiments/figures.hpp"
#include "shakearray/experiments/output.hpp"
#include "shakearray/experiments/run.hpp"

namespace shakearray::app {

namespace fs = std::filesystem;
using nlohmann::json;

Config load_config(const CommandLine& cl) {
  Config c;
  if (cl.config_file) c.merge_file(*cl.config_file);
  for (const std::string& s : cl.sets) c.set(s);
  return c;
}

namespace {

json poles_json(const Eigen::VectorXcd& p) {
  json out = json::array();
  for (const auto& z : p) {
    const double wn = std::abs(z);
    out.push_back({{"re_rad_s", z.real()},
                   {"im_rad_s", z.imag()},
                   {"natural_frequency_hz", wn / (2.0 * 3.14159265358979323846)},
                   {"damping_ratio", wn > 0.0 ? -z.real() / wn : 1.0}});
  }
  return out;
}

json signals_json(const std::vector<Signal>& s) {
  json out = json::array();
  for (const auto& x : s) out.push_back({{"name", x.name}, {"unit", x.unit}});
  return out;
}

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json r = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(std::move(r));
  }
  return rows;
}

json state_space_json(const ClosedLoop& loop) {
  const StateSpace& s = loop.system;
  return {{"description",
           "ShakeArray N-table loop under three-variable control: reference accelerations in, plant outputs out"},
          {"convention", "x' = A x + B u, y = C x + D u; continuous time; SI units (each signal's unit given)"},
          {"A", matrix_json(s.A)},
          {"B", matrix_json(s.B)},
          {"C", matrix_json(s.C)},
          {"D", matrix_json(s.D)},
          {"states", signals_json(s.states)},
          {"inputs", signals_json(s.inputs)},
          {"outputs", signals_json(s.outputs)},
          {"loop_poles", poles_json(loop.loop_poles)},
          {"note",
           "The first 2N states (table{i}.reference_velocity, table{i}.reference_displacement) are the reference "
           "generator's integrators (eigenvalues 0): feed-forward, outside every feedback path. loop_poles are the "
           "eigenvalues of the rest, the closed feedback loop."}};
}

}  // namespace

int run_freq(const CommandLine& cl) {
  const Config config = load_config(cl);
  check_output_target(cl.out);
  if (cl.export_state_space && std::filesystem::is_directory(*cl.export_state_space))
    throw std::invalid_argument("--export-state-space '" + cl.export_state_space->string() +
                                "' is a folder, not a file");
  const FrequencyGrid grid = config.frequency_grid();
  const ConfiguredLoop configured = configured_loop(config);
  const ClosedLoop& loop = configured.loop;
  const int N = loop.n_tables;
  const std::vector<double> f = log_frequencies(grid.f_min_hz, grid.f_max_hz, grid.points);
  const std::vector<Eigen::MatrixXcd> H = loop_frequency_response(loop, f);
  std::vector<ComplexColumn> cols;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      ComplexColumn c{"H" + std::to_string(i + 1) + std::to_string(j + 1), {}};
      for (const Eigen::MatrixXcd& Hk : H) c.values.push_back(Hk(i, j));
      cols.push_back(std::move(c));
    }

  StagedOutput out(cl.out);
  write_complex_csv(out.file("frequency_response.csv"), f, cols);
  json cfg = resolved_config_json(config);
  cfg["closed_loop_poles"] = poles_json(loop.loop_poles);
  write_text(out.file("config.json"), cfg.dump(2) + "\n");
  if (cl.plots) {
    // A Bode figure per reference, a curve per table: for a large array, tables 1 to
    // kMaxFigureTables only, from a CSV of just those columns (removed once drawn).
    const int shown = std::min(N, kMaxFigureTables);
    std::filesystem::path csv = out.file("frequency_response.csv");
    if (shown < N) {
      std::vector<ComplexColumn> few;
      for (int i = 0; i < shown; ++i)
        for (int j = 0; j < shown; ++j) few.push_back(cols[static_cast<std::size_t>(i * N + j)]);
      csv = out.file("bode_data.csv");
      write_complex_csv(csv, f, few);
    }
    for (int j = 0; j < shown; ++j) {
      BodeFigure fig;
      fig.csv = csv;
      fig.png = out.file("bode_reference" + std::to_string(j + 1) + ".png");
      fig.title = (configured.compensator.empty() ? std::string("TVC") : "TVC + " + configured.compensator) +
                  " loop: acceleration of each table per reference acceleration of table " + std::to_string(j + 1) +
                  (shown < N ? " (tables 1-" + std::to_string(shown) + " of " + std::to_string(N) + ")" : "");
      fig.f_min_hz = grid.f_min_hz;
      fig.f_max_hz = grid.f_max_hz;
      fig.band_lo_hz = 0.4;
      fig.band_hi_hz = 50.0;
      for (int i = 0; i < shown; ++i) {
        const std::string h = "H" + std::to_string(i + 1) + std::to_string(j + 1);
        fig.curves.push_back({h, h + " (table " + std::to_string(i + 1) + ")"});
      }
      draw_bode(fig);
    }
    if (shown < N) std::filesystem::remove(csv);
  }
  out.commit();
  // The state-space export sits outside DIR, written once DIR is complete (a device or a
  // FIFO is written through, a regular file replaced only when the new one is whole).
  if (cl.export_state_space) write_file_outside(*cl.export_state_space, state_space_json(loop).dump(1) + "\n");

  std::cout << "freq: " << N << " table(s), " << loop.loop_poles.size() << " closed-loop poles, all stable; "
            << f.size() << " frequencies " << grid.f_min_hz << "-" << grid.f_max_hz << " Hz -> "
            << out.target().string() << "\n";
  return 0;
}

}  // namespace shakearray::app
