// Speed of identification (target: a 60 s record at 4096 Hz, 8 hydraulic
// parameters, time-domain output error, converged in under 5 s on one core).
//
// The record is the bare table (identify/synthetic.hpp): 30 dB noise on acceleration and
// delta p, the drive band-limited to 0.3-400 Hz. The fit starts 10 to 30 % off the truth
// in every parameter (identify::perturbed_table, as tests/test_identify.cpp) and fits mass, beta/V, K_ce, k_q, the
// valve's and the sensors' frequency and damping. Timed: the whole fit_hydraulic call
// (band checks, H1, the frequency-domain start, the time-domain fit, covariance, the
// comparison); the record's generation is outside.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace {

using namespace shakearray;

TEST_CASE("identify: hydraulic, 60 s at 4096 Hz, 8 parameters, time domain", "[identify]") {
  identify::SyntheticTable s;
  s.duration_s = 60.0;
  const identify::LabRecord rec = identify::synthetic_table_record(Config(), s);
  identify::HydraulicSpec h;
  h.start = identify::perturbed_table(identify::synthetic_table_truth(Config()), true);
  h.fit.push_back("sensor_hz");
  h.fit.push_back("sensor_zeta");
  h.common.input = "drive";
  h.common.outputs = {"acceleration", "delta_p"};
  h.common.domain = identify::Domain::kTime;
  // Five runs, timed one by one (a run takes seconds: Catch2's sampling of 100 would take
  // minutes and say no more).
  identify::FitResult last;
  double worst = 0.0, sum = 0.0;
  constexpr int kRuns = 5;
  for (int i = 0; i < kRuns; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    last = identify::fit_hydraulic(rec, h);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    worst = std::max(worst, dt);
    sum += dt;
  }
  REQUIRE(last.solve.converged);
  std::printf("identify: %zu samples, %zu parameters, %d iterations; mean %.2f s, worst %.2f s of %d runs (target < 5 s)\n",
              rec.samples, last.parameters.size(), last.solve.iterations, sum / kRuns, worst, kRuns);
  for (const auto& p : last.parameters) std::printf("  %-24s %.6g +- %.2g\n", p.name.c_str(), p.value, p.std);
  CHECK(worst < 5.0);
}

}  // namespace
