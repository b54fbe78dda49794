#include <algorithm>
#include <cstdio>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/experiments/output/mat_file.hpp"
#include "shakearray/experiments/runs/identify_run.hpp"

namespace shakearray::app {

int run_identify(const CommandLine& cl) {
  // A fit that did not converge is written to DIR.failed, never over DIR (an earlier good
  // fit stays), as simulate does with a run that diverged.
  const auto [run, target] = run_staged(
      cl, [](const Config& c) { return shakearray::run_identify(c); },
      [&](const Config&, const IdentifyRun& r, const std::filesystem::path& dir) {
        const nlohmann::json fit = fit_json(r);
        write_text(dir / "fit.json", fit.dump(2) + "\n");
        if (cl.mat) {  // identify.mat: the fit, its parameters with their standard errors
          MatFile mat(dir / "identify.mat");
          mat.json("fit", fit);
          mat.close();
        }
        write_text(dir / "fit.toml", fit_toml(r));
        write_identify_report(r, dir, cl.plots);
        return r.fit.solve.converged;
      });
  const identify::FitResult& f = run.fit;
  for (const std::string& w : f.warnings) std::fprintf(stderr, "shakearray: warning: %s\n", w.c_str());
  if (!f.solve.converged) {
    std::fprintf(stderr, "shakearray: error: the %s fit did not converge (%s); its values, marked so, are in %s\n",
                 f.kind.c_str(), f.solve.termination.c_str(), target.string().c_str());
    return 3;
  }
  std::printf("identify: %s fit of %zu samples at %g Hz, %zu parameters (%zu not identifiable), %zu warnings -> %s\n",
              f.kind.c_str(), run.record.samples, run.record.fs_hz, f.parameters.size(),
              static_cast<std::size_t>(std::count_if(f.parameters.begin(), f.parameters.end(),
                                                     [](const identify::FitParameter& p) { return !p.identifiable; })),
              f.warnings.size(), target.string().c_str());
  return 0;
}

}  // namespace shakearray::app
