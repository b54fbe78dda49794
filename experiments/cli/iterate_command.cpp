#include <cstdio>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/experiments/output/mat_file.hpp"
#include "shakearray/iterate/drive_file.hpp"
#include "shakearray/experiments/runs/iterate_report.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace shakearray::app {

int run_iterate(const CommandLine& cl) {
  // An iteration that diverged, failed a run, or whose matrix was refused writes what it
  // has (the best drive so far) to DIR.failed, never over DIR.
  const auto [run, target] = run_staged(
      cl, [](const Config& c) { return run_drive_iteration(c); },
      [&](const Config& c, const IterateRun& r, const std::filesystem::path& dir) {
        write_text(dir / "config.json", resolved_config_json(c).dump(2) + "\n");
        write_iterate_outputs(r, dir, cl.plots);
        if (r.failure.empty() && r.result.best_iteration >= 0)
          write_drive_csv(dir / "drive.csv", r.result.best_drive, r.fs_hz);
        if (cl.mat) {  // iterate.mat: iterate.json's struct and the best drive's table
          MatFile mat(dir / "iterate.mat");
          mat.json("iterate", iterate_json(r));
          const iterate::Drive& d = r.result.best_drive;
          std::vector<std::string> names{"t_s"};
          std::vector<std::vector<double>> cols(1);
          if (r.failure.empty() && r.result.best_iteration >= 0) {
            for (const std::string& column : iterate::drive_columns(static_cast<int>(d.a.size()))) names.push_back(column);
            for (std::size_t k = 0; k < (d.a.empty() ? 0 : d.a[0].size()); ++k)
              cols[0].push_back(static_cast<double>(k) / r.fs_hz);
            for (std::size_t i = 0; i < d.a.size(); ++i)
              for (const auto* x : {&d.a[i], &d.v[i], &d.d[i]}) cols.push_back(*x);
          }
          write_table(mat, names, cols);
          mat.close();
        }
        return r.ok();
      });
  if (!run.failure.empty()) {
    std::fprintf(stderr, "shakearray: error: %s; the measured matrix is in %s\n", run.failure.c_str(),
                 target.string().c_str());
    return 3;
  }
  if (!run.ok()) {
    std::fprintf(stderr, "shakearray: error: drive iteration: %s; what was done is in %s\n", run.result.message.c_str(),
                 target.string().c_str());
    return 3;
  }
  const iterate::IterationStep& best = run.result.steps[static_cast<std::size_t>(run.result.best_iteration)];
  std::printf("iterate: %s; best run %d, worst J2 %.2f %% -> %s\n", run.result.message.c_str(),
              run.result.best_iteration, worst_acceleration_nrms_percent(best.metrics), target.string().c_str());
  return 0;
}

}  // namespace shakearray::app
