// 07: tuning from a program. Two problems on the default dual tables with the specimen:
//   1. the library's optimizer on a problem of your own: the DOB's Q-filter cutoff by
//      NLopt (LN_BOBYQA) on the frequency view's H12 peak, a loop measure;
//   2. the configured [tune] section (the flat objective over design_tvc's targets), as
//      `shakearray tune` runs it, without its report.
// Checks: every tuned point is feasible and no worse than its start.
#include <cstdio>

#include "shakearray/core/loop.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/runs/tune_run.hpp"
#include "shakearray/tune/loop_measures.hpp"
#include "shakearray/tune/optimizer.hpp"

namespace sa = shakearray;

int main() {
  // 1. A problem of your own: minimize the H12 peak over the DOB's cutoff, keeping the
  //    loop's least damping ratio >= 0.05.
  sa::Config c;
  c.set("compensator.name=\"dob\"");
  const sa::ModelParams model = c.model();
  const sa::tune::Band band{0.4, 50.0, 200};
  const sa::tune::Objective h12_peak = [&](std::span<const double> x) {
    sa::tune::Evaluation e;
    sa::Config k = c;
    k.set("compensator.cutoff_hz=" + sa::toml_float(x[0]));
    const auto comp = sa::make_compensator(k, model, 4096.0);
    const sa::tune::BandResponse h = sa::tune::band_response(sa::feedback_loop(model, comp->realization()), 2, band);
    double peak = -1e300;
    for (const auto& m : h.h) peak = std::max(peak, 20.0 * std::log10(std::abs(m(1, 0))));
    e.objective = peak;
    e.constraints.push_back({"least_damping_ratio", sa::tune::least_damping(h.poles).least_ratio, 0.05, false});
    return e;
  };
  sa::tune::OptimizerOptions o;
  o.algorithm = "LN_BOBYQA";
  o.max_evaluations = 60;
  const sa::tune::OptimizerResult r = sa::tune::minimize({{"cutoff_hz", 5.0, 1.0, 50.0, true}}, h12_peak, o);
  std::printf("DOB cutoff %.3g -> %.3g Hz: H12 peak %.2f -> %.2f dB (%d evaluations, %s)\n", r.x_initial[0], r.x[0],
              r.initial.objective, r.optimum.objective, r.evaluations, r.stopped.c_str());

  // 2. The configuration's [tune] section.
  const sa::Config d;
  const sa::TuneProblem p(d);
  const sa::tune::OptimizerResult t = sa::tune::minimize(
      p.variables(), [&](std::span<const double> x) { return p.evaluate(d, x, false); },
      sa::optimizer_options(p.section()));
  std::printf("TVC design targets, flat: objective %.4f -> %.4f dB (%d evaluations)\n", t.initial.objective,
              t.optimum.objective, t.evaluations);

  const bool ok = r.feasible() && r.optimum.objective <= r.initial.objective && t.feasible() &&
                  t.optimum.objective <= t.initial.objective;
  std::printf("example 07: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
