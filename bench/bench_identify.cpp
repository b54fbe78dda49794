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

namespace {

// A two-mode fit of a 37,000-sample record at 99.993 Hz (a real DAQ's rate) over segment
// lengths from 20 to 100 s: before the Bluestein FFT, a segment that rounds to a prime
// (81.92 s -> 8191 samples) cost 3.8 s against 0.13 s at 8192 (issue 32).
TEST_CASE("identify: two modes, 37,000 samples at 99.993 Hz, every segment_s from 20 to 100 s", "[identify][lengths]") {
  identify::SyntheticSpecimen s;
  s.fs_hz = 99.993;
  s.duration_s = 37000.0 / s.fs_hz;
  s.band_lo_hz = 0.5;
  s.band_hi_hz = 40.0;
  identify::SpecimenTruth truth;
  const identify::LabRecord rec = identify::synthetic_specimen_record(s, &truth);
  identify::ModalSpec m;
  m.modes = 2;
  m.common.input = "base";
  m.common.outputs = {"floor3"};
  m.common.band_lo_hz = 0.5;
  m.common.band_hi_hz = 0.5 * (truth.frequency_hz[1] + truth.frequency_hz[2]);
  // Every segment length from 20 s in steps of 0.25 s, up to the longest the record allows
  // (identify asks for 4 segment lengths of record: 92.5 s here, so 92.5-100 s is refused
  // at once), and the lengths whose sample counts are primes (the worst for a mixed-radix FFT).
  std::vector<double> segments;
  const double longest = static_cast<double>(rec.samples) / rec.fs_hz / 4.0;
  for (double seg = 20.0; seg <= longest; seg += 0.25) segments.push_back(seg);
  for (double seg : {81.92, 40.96, 61.43, 20.47}) segments.push_back(seg);
  double worst = 0.0, worst_seg = 0.0, sum = 0.0;
  for (double seg : segments) {
    m.common.segment_s = seg;
    const auto t0 = std::chrono::steady_clock::now();
    const identify::FitResult r = identify::fit_modal(rec, m);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sum += dt;
    if (dt > worst) {
      worst = dt;
      worst_seg = seg;
    }
    CHECK(r.solve.converged);
  }
  std::printf("identify, two modes at 99.993 Hz: %zu segment lengths from 20 to %.2f s, mean %.3f s, worst %.3f s at "
              "segment_s = %.2f (target <= 0.3 s)\n",
              segments.size(), longest, sum / static_cast<double>(segments.size()), worst, worst_seg);
  CHECK(worst <= 0.3);
}

}  // namespace
