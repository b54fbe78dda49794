// Speed of tuning (targets, 2 cores):
//   one frequency-view evaluation of the objective well under 1 ms;
//   a flat tuning of TVC converged in under 2 s;
//   a tracking tuning of one compensator on one record in under 30 s.
// And the calibration of the paper's TVC (no target given): one match evaluation,
// and its whole search (hidden: ./build/bench/shakearray_bench "[tune_calibration]").
// The evaluation is TuneProblem::evaluate as the search calls it: the candidate set into
// the configuration, the model and compensator built, the bare and loaded loops (poles,
// 200-point band) and, where margins are constrained, the valve-input margins (400 points).
// The tunings are tune::minimize on those evaluations (the search alone; run_tune's
// report runs after it are outside).
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "shakearray/experiments/paper/paper.hpp"
#include "shakearray/experiments/runs/tune_run.hpp"

namespace {

using namespace shakearray;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// tune::minimize on the configuration's [tune] problem, the search alone (with the training
// runs where the objective tracks), timed.
tune::OptimizerResult timed_search(const Config& c, const TuneProblem& p, double* seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  tune::OptimizerResult r = tune::minimize(
      p.variables(), [&](std::span<const double> x) { return p.evaluate(c, x, p.runs_records()); },
      optimizer_options(p.section()));
  *seconds = seconds_since(t0);
  return r;
}

TEST_CASE("tune: one frequency-view evaluation", "[tune]") {
  Config flat;  // the default [tune]: flat, TVC design targets, margins constrained
  const TuneProblem p(flat);
  const std::vector<double> x{2.0, 40.0, 0.9};
  Config no_margins = flat;
  no_margins.set("tune.min_gain_margin_db=0.0");
  no_margins.set("tune.min_phase_margin_deg=0.0");
  const TuneProblem q(no_margins);
  BENCHMARK("flat objective, margins constrained") { return p.evaluate(flat, x, false).objective; };
  BENCHMARK("flat objective, no margins") { return q.evaluate(no_margins, x, false).objective; };
}

// The calibration of configs/paper_calibrated.toml: its configuration, compiled
// into the bench from the source tree's configs/paper_calibration.toml.
Config calibration() {
  Config c;
  c.merge_file(std::filesystem::path(SHAKEARRAY_SOURCE_DIR) / "configs" / "paper_calibration.toml");
  return c;
}

TEST_CASE("tune: one match evaluation of the calibration", "[tune]") {
  // The match objective (the H12 peak refined on the exact response, 400 + 400 points) with
  // 0.2 flat, the bare-deviation, damping and margin constraints, at the calibrated gains.
  const Config c = calibration();
  const TuneProblem p(c);
  const Config at = paper::with_calibrated_tvc(c);
  const ModelParams m = at.model();
  const std::vector<double> x{m.tvc.ka_ref_s2_per_m, m.tvc.kv_ref_s_per_m, m.tvc.kd_ref_per_m,
                              m.tvc.ka_fb_s2_per_m,  m.tvc.kv_fb_s_per_m,  m.tvc.kd_fb_per_m};
  BENCHMARK("match + flat, constraints of the calibration") { return p.evaluate(c, x, false).objective; };
}

TEST_CASE("tune: the calibration's whole search (GN_ISRES, 20000 evaluations)", "[.][tune_calibration]") {
  const Config c = calibration();
  const TuneProblem p(c);
  double s = 0.0;
  const tune::OptimizerResult r = timed_search(c, p, &s);
  TuneMeasures m;
  (void)p.evaluate(c, r.x, false, &m);
  std::printf("calibration search: %d evaluations in %.1f s, H12 peak %.3f dB at %.3f Hz, objective %.4g\n",
              r.evaluations, s, m.features.h12_peak.db, m.features.h12_peak.f_hz, r.optimum.objective);
  CHECK(r.feasible());
  CHECK(std::abs(m.features.h12_peak.db - 7.0) < 0.5);
}

TEST_CASE("tune: a flat tuning of TVC and a tracking tuning of the DOB", "[tune][tune_search]") {
  {
    Config c;
    const TuneProblem p(c);
    double s = 0.0;
    const tune::OptimizerResult r = timed_search(c, p, &s);
    std::printf("flat TVC tuning (LN_COBYLA, 3 design targets): %d evaluations, %.3f s, %.2f ms each, %s\n",
                r.evaluations, s, 1e3 * s / r.evaluations, r.stopped.c_str());
    CHECK(r.feasible());
  }
  {
    Config c;
    c.set("compensator.name=\"dob\"");
    c.set("tune.parameters=[\"compensator.cutoff_hz\"]");
    c.set("tune.lower=[1.0]");
    c.set("tune.upper=[100.0]");
    c.set("tune.objectives=[\"tracking\"]");
    c.set("tune.weights=[1.0]");
    const TuneProblem p(c);
    double s = 0.0;
    const tune::OptimizerResult r = timed_search(c, p, &s);
    std::printf("tracking DOB tuning (LN_COBYLA, cutoff_hz, El Centro): %d evaluations, %.2f s, %.0f ms each, %s\n",
                r.evaluations, s, 1e3 * s / r.evaluations, r.stopped.c_str());
    CHECK(r.feasible());
  }
}

}  // namespace
