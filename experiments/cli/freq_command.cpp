#include <iostream>
#include <optional>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/output/mat_file.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/runs/plugins.hpp"

namespace shakearray::app {

Config load_config(const CommandLine& cl) {
  Config c;
  for (const std::filesystem::path& file : cl.config_files) c.merge_file(file);
  for (const std::string& s : cl.sets) c.set(s);
  load_configured_plugins(c);
  return c;
}

int run_freq(const CommandLine& cl) {
  const Config config = load_config(cl);
  check_output_target(cl.out);
  // The export's place checked before the work, and staged before DIR is committed.
  std::optional<OutsideFile> exported;
  if (cl.export_state_space) {
    try {
      exported.emplace(*cl.export_state_space);
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(std::string("--export-state-space: ") + e.what());
    }
  }
  const FrequencyGrid grid = config.frequency_grid();
  const ConfiguredLoop configured = configured_loop(config);
  const ClosedLoop& loop = configured.loop;
  const std::vector<double> f = log_frequencies(grid.f_min_hz, grid.f_max_hz, grid.points);
  const std::vector<ComplexColumn> cols = frf_columns(loop_frequency_response(loop, f));

  StagedOutput out(cl.out);
  write_complex_csv(out.file("frequency_response.csv"), f, cols);
  nlohmann::json cfg = resolved_config_json(config);
  cfg["closed_loop_poles"] = poles_json(loop.loop_poles);
  write_text(out.file("config.json"), cfg.dump(2) + "\n");
  if (cl.plots)
    draw_loop_bodes(out.staging(), out.file("frequency_response.csv"), f, cols, loop.n_tables,
                    configured.compensator.empty() ? configured.model.loop_name()
                                                   : configured.model.loop_name() + " + " + configured.compensator,
                    grid.f_min_hz, grid.f_max_hz);
  if (cl.mat) {
    // frequency_response.mat: the response, the loop's state space and the configuration
    MatFile mat(out.file("frequency_response.mat"));
    std::vector<std::string> names;
    std::vector<std::vector<std::complex<double>>> values;
    for (const ComplexColumn& c : cols) names.push_back(c.prefix), values.push_back(c.values);
    write_frequency_response(mat, f, names, values);
    const auto pairs = [](const std::vector<Signal>& s) {
      std::vector<std::pair<std::string, std::string>> p;
      for (const Signal& x : s) p.emplace_back(x.name, x.unit);
      return p;
    };
    const StateSpace& ss = loop.system;
    write_state_space(mat, ss.A, ss.B, ss.C, ss.D, pairs(ss.states), pairs(ss.inputs), pairs(ss.outputs));
    mat.json("config", cfg);
    mat.close();
  }
  // The state-space export sits outside DIR: staged whole first, put in place once DIR is.
  if (exported) exported->stage(state_space_json(loop).dump(1) + "\n");
  out.commit();
  if (exported) exported->commit();

  std::cout << "freq: " << loop.n_tables << " table(s), " << loop.loop_poles.size()
            << " closed-loop poles, all stable; " << f.size() << " frequencies " << grid.f_min_hz << "-"
            << grid.f_max_hz << " Hz -> " << out.target().string() << "\n";
  return 0;
}

}  // namespace shakearray::app
