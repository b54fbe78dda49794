#include <algorithm>
#include <cstdio>

#include "commands.hpp"
#include "shakearray/experiments/iterate_report.hpp"
#include "shakearray/experiments/output.hpp"
#include "shakearray/experiments/run.hpp"

namespace shakearray::app {

int run_iterate(const CommandLine& cl) {
  const Config config = load_config(cl);
  // An iteration that diverged, failed a run, or whose matrix was refused writes what it
  // has (the best drive so far) to DIR.failed, never over DIR.
  const std::filesystem::path failed = failed_target(cl.out);
  check_output_target(cl.out);
  check_output_target(failed);
  const IterateRun run = run_drive_iteration(config);
  StagedOutput out(cl.out);
  write_text(out.file("config.json"), resolved_config_json(config).dump(2) + "\n");
  write_iterate_outputs(run, out.staging(), cl.plots);
  if (run.failure.empty() && run.result.best_iteration >= 0)
    write_drive_csv(out.file("drive.csv"), run.result.best_drive, run.fs_hz);
  if (!run.ok()) out.retarget(failed);
  out.commit();
  if (!run.failure.empty()) {
    std::fprintf(stderr, "shakearray: error: %s; the measured matrix is in %s\n", run.failure.c_str(),
                 out.target().string().c_str());
    return 3;
  }
  if (!run.ok()) {
    std::fprintf(stderr, "shakearray: error: drive iteration: %s; what was done is in %s\n", run.result.message.c_str(),
                 out.target().string().c_str());
    return 3;
  }
  const iterate::IterationStep& best = run.result.steps[static_cast<std::size_t>(run.result.best_iteration)];
  std::printf("iterate: %s; best run %d, worst J2 %.2f %% -> %s\n", run.result.message.c_str(),
              run.result.best_iteration, worst_acceleration_nrms_percent(best.metrics), out.target().string().c_str());
  return 0;
}

}  // namespace shakearray::app
