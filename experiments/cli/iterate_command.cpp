#include <cstdio>

#include "shakearray/experiments/cli/commands.hpp"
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
