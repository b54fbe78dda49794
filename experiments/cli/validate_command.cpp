#include <cstdio>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/experiments/runs/validate_run.hpp"

namespace shakearray::app {

// Held-out lab records through the configuration (usually a fitted plant): validate.json
// and report.md in DIR; exit 3, the results in DIR all the same, when a channel fits below
// validate.min_fit_percent (a model not good enough to tune on is a result, not a failure
// to compute one).
int run_validate(const CommandLine& cl) {
  const Config config = load_config(cl);
  check_output_target(cl.out);
  const ValidationRun run = run_validation(config);
  StagedOutput out(cl.out);
  write_validation(run, out.staging(), cl.plots);
  out.commit();
  std::size_t channels = 0;
  for (const ValidationRecord& r : run.records) channels += r.channels.size();
  std::printf("validate: %zu record(s), %zu channel(s), worst fit %.4g %% (validate.min_fit_percent = %.4g %%) -> %s\n",
              run.records.size(), channels, run.worst_fit_percent(), run.min_fit_percent, out.target().string().c_str());
  if (!run.passed()) {
    std::fprintf(stderr, "shakearray: error: a channel fits %.4g %%, below validate.min_fit_percent = %.4g %% (%s)\n",
                 run.worst_fit_percent(), run.min_fit_percent, (out.target() / "report.md").string().c_str());
    return 3;
  }
  return 0;
}

}  // namespace shakearray::app
