#include <cstdio>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/experiments/output/mat_file.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/runs/tune_report.hpp"

namespace shakearray::app {

int run_tune(const CommandLine& cl) {
  // A tuning that found no feasible point writes what it found to DIR.failed, never over DIR.
  const auto [run, target] = run_staged(
      cl, [](const Config& c) { return shakearray::run_tune(c); },
      [&](const Config& c, const TuneRun& r, const std::filesystem::path& dir) {
        write_text(dir / "config.json", resolved_config_json(c).dump(2) + "\n");
        write_tune_outputs(r, dir, cl.plots);
        if (cl.mat) {  // tune.mat: tune.json's struct and the trajectory's table
          MatFile mat(dir / "tune.mat");
          mat.json("tune", tune_json(r));
          std::vector<std::vector<double>> cols(3);
          for (const tune::TrajectoryPoint& t : r.result.trajectory) {
            cols[0].push_back(t.evaluation);
            cols[1].push_back(t.objective);
            cols[2].push_back(t.best);
          }
          write_table(mat, {"evaluation", "objective", "best"}, cols);
          mat.close();
        }
        return r.ok();
      });
  if (!run.ok()) {
    std::string violated;
    for (const tune::ConstraintValue& c : run.result.optimum.constraints)
      if (!c.satisfied()) violated += (violated.empty() ? "" : ", ") + c.name;
    if (!run.result.optimum.failure.empty()) violated += (violated.empty() ? "" : "; ") + run.result.optimum.failure;
    std::fprintf(stderr,
                 "shakearray: error: tune: no feasible point in %d evaluations (violated: %s); the closest is in %s\n",
                 run.result.evaluations, violated.c_str(), target.string().c_str());
    return 3;
  }
  std::printf("tune: %s, %d evaluations, objective %.4g -> %.4g (%s) -> %s\n", run.section.algorithm.c_str(),
              run.result.evaluations, run.initial.objective, run.tuned.objective, run.result.stopped.c_str(),
              target.string().c_str());
  return 0;
}

}  // namespace shakearray::app
