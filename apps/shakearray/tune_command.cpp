#include <cstdio>

#include "commands.hpp"
#include "shakearray/experiments/output.hpp"
#include "shakearray/experiments/run.hpp"
#include "shakearray/experiments/tune_report.hpp"

namespace shakearray::app {

int run_tune(const CommandLine& cl) {
  const Config config = load_config(cl);
  // A tuning that found no feasible point writes what it found to DIR.failed, never over DIR.
  const std::filesystem::path failed = failed_target(cl.out);
  check_output_target(cl.out);
  check_output_target(failed);
  const TuneRun run = run_tune(config);
  StagedOutput out(cl.out);
  write_text(out.file("config.json"), resolved_config_json(config).dump(2) + "\n");
  write_tune_outputs(run, out.staging(), cl.plots);
  if (!run.ok()) out.retarget(failed);
  out.commit();
  if (!run.ok()) {
    std::string violated;
    for (const tune::ConstraintValue& c : run.result.optimum.constraints)
      if (!c.satisfied()) violated += (violated.empty() ? "" : ", ") + c.name;
    if (!run.result.optimum.failure.empty()) violated += (violated.empty() ? "" : "; ") + run.result.optimum.failure;
    std::fprintf(stderr,
                 "shakearray: error: tune: no feasible point in %d evaluations (violated: %s); the closest is in %s\n",
                 run.result.evaluations, violated.c_str(), out.target().string().c_str());
    return 3;
  }
  std::printf("tune: %s, %d evaluations, objective %.4g -> %.4g (%s) -> %s\n", run.section.algorithm.c_str(),
              run.result.evaluations, run.initial.objective, run.tuned.objective, run.result.stopped.c_str(),
              out.target().string().c_str());
  return 0;
}

}  // namespace shakearray::app
