#include <algorithm>
#include <cstdio>

#include "commands.hpp"
#include "shakearray/experiments/identify_run.hpp"
#include "shakearray/experiments/output.hpp"

namespace shakearray::app {

int run_identify(const CommandLine& cl) {
  const Config config = load_config(cl);
  // A fit that did not converge is written to DIR.failed, never over DIR (an earlier good
  // fit stays), as simulate does with a run that diverged.
  const std::filesystem::path failed = failed_target(cl.out);
  check_output_target(cl.out);
  check_output_target(failed);
  const IdentifyRun run = shakearray::run_identify(config);
  const identify::FitResult& f = run.fit;
  StagedOutput out(cl.out);
  write_text(out.file("fit.json"), fit_json(run).dump(2) + "\n");
  write_text(out.file("fit.toml"), fit_toml(run));
  write_identify_report(run, out.staging(), cl.plots);
  if (!f.solve.converged) out.retarget(failed);
  out.commit();
  for (const std::string& w : f.warnings) std::fprintf(stderr, "shakearray: warning: %s\n", w.c_str());
  if (!f.solve.converged) {
    std::fprintf(stderr, "shakearray: error: the %s fit did not converge (%s); its values, marked so, are in %s\n",
                 f.kind.c_str(), f.solve.termination.c_str(), out.target().string().c_str());
    return 3;
  }
  std::printf("identify: %s fit of %zu samples at %g Hz, %zu parameters (%zu not identifiable), %zu warnings -> %s\n",
              f.kind.c_str(), run.record.samples, run.record.fs_hz, f.parameters.size(),
              static_cast<std::size_t>(std::count_if(f.parameters.begin(), f.parameters.end(),
                                                     [](const identify::FitParameter& p) { return !p.identifiable; })),
              f.warnings.size(), out.target().string().c_str());
  return 0;
}

}  // namespace shakearray::app
