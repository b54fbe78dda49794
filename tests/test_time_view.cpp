// The time view against the frequency view: sines in steady state, the digital loop's
// own frequency response, and an H1 estimate from a noise run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "shakearray/experiments/runs/alloc_counter.hpp"
#include "shakearray/core/analytic.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/simulator.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// Phasor of y relative to sin(wt), fitted over the last whole periods (about 5 s).
cd sine_phasor(const std::vector<double>& y, double f, double fs) {
  const double w = 2.0 * kPi * f;
  const double per = fs / f;
  const auto n = static_cast<std::size_t>(std::llround(std::floor(5.0 * f) * per));
  const std::size_t s0 = y.size() - n;
  double s = 0.0, c = 0.0;
  for (std::size_t k = s0; k < y.size(); ++k) {
    const double t = static_cast<double>(k) / fs;
    s += y[k] * std::sin(w * t);
    c += y[k] * std::cos(w * t);
  }
  return {2.0 * s / static_cast<double>(n), 2.0 * c / static_cast<double>(n)};
}

double db(cd h) { return 20.0 * std::log10(std::abs(h)); }
double phase_diff_deg(cd a, cd b) { return std::arg(a / b) * 180.0 / kPi; }

TEST(TimeView, SineSteadyStateMatchesTheDigitalLoopFrequencyView) {
  const ModelParams p = model_with();
  for (int delay : {0, 2}) {
    SimulationOptions o;
    o.delay_samples = delay;
    Simulator sim(p, o);
    for (double f : {1.0, 5.0, 9.0, 20.0, 50.0}) {
      const auto n = static_cast<std::size_t>(o.sample_rate_hz * 20.0);
      const Reference refs[2] = {testing::sine_reference(f, o.sample_rate_hz, n),
                                 testing::at_rest(o.sample_rate_hz, n)};
      TimeHistory log;
      ASSERT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
      const Eigen::MatrixXcd Hd = sim.digital_frf(f);
      const cd h11 = sine_phasor(log.channel("table1.acceleration_m_s2"), f, o.sample_rate_hz);
      const cd h21 = sine_phasor(log.channel("table2.acceleration_m_s2"), f, o.sample_rate_hz);
      SCOPED_TRACE("f = " + std::to_string(f) + " Hz, delay " + std::to_string(delay));
      EXPECT_NEAR(db(h11), db(Hd(0, 0)), 0.05);
      EXPECT_NEAR(phase_diff_deg(h11, Hd(0, 0)), 0.0, 0.5);
      EXPECT_NEAR(db(h21), db(Hd(1, 0)), 0.05);
      EXPECT_NEAR(phase_diff_deg(h21, Hd(1, 0)), 0.0, 0.5);
    }
  }
}

// The digital loop differs from the continuous one by its zero-order hold. That
// difference must vanish like the sample period: halving T halves it.
TEST(TimeView, DigitalLoopConvergesToTheContinuousLoopAsTheSamplePeriodShrinks) {
  const ModelParams p = model_with();
  const ClosedLoop loop = build_closed_loop(p);
  SimulationOptions slow, fast;
  slow.sample_rate_hz = 2048.0;
  fast.sample_rate_hz = 8192.0;
  const Simulator s_slow(p, slow), s_fast(p, fast);
  for (double f : {5.0, 9.0, 20.0, 50.0}) {
    const cd h = loop.acceleration_frf(f)(0, 0);
    const double e_slow = std::abs(s_slow.digital_frf(f)(0, 0) - h);
    const double e_fast = std::abs(s_fast.digital_frf(f)(0, 0) - h);
    EXPECT_NEAR(e_fast / e_slow, 0.25, 0.05) << "f = " << f;  // 4x the rate, 1/4 the error
  }
  // At the default 4096 Hz, below 20 Hz the hold moves H11 by less than 0.05 dB and 0.5 deg.
  const Simulator s_def(p, SimulationOptions{});
  for (double f : {1.0, 2.0, 5.0, 10.0, 20.0}) {
    const cd hd = s_def.digital_frf(f)(0, 0), h = loop.acceleration_frf(f)(0, 0);
    EXPECT_NEAR(db(hd), db(h), 0.05) << f;
    EXPECT_NEAR(phase_diff_deg(hd, h), 0.0, 0.5) << f;
  }
}

TEST(TimeView, H1EstimateFromANoiseRunMatchesTheAnalyticH11AndH12) {
  const ModelParams p = model_with();
  SimulationOptions o;  // 4096 Hz
  Simulator sim(p, o);
  const double fs = o.sample_rate_hz;
  const std::size_t n = static_cast<std::size_t>(fs * 400.0);
  std::vector<double> a = band_limited_noise(n, fs, 0.3, 80.0, /*seed=*/20261213);
  Reference r1;
  r1.fs_hz = fs;
  integrate_periodic(a, fs, &r1.velocity_m_s, &r1.displacement_m);
  r1.acceleration_m_s2 = a;
  const Reference refs[2] = {r1, testing::at_rest(fs, n)};
  TimeHistory log;
  ASSERT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
  const std::size_t skip = static_cast<std::size_t>(fs * 8.0);  // start-up transient
  const std::vector<double> u(a.begin() + static_cast<std::ptrdiff_t>(skip), a.end());
  const auto y1 = log.channel("table1.acceleration_m_s2"), y2 = log.channel("table2.acceleration_m_s2");
  const std::vector<double> a1(y1.begin() + static_cast<std::ptrdiff_t>(skip), y1.end()),
      a2(y2.begin() + static_cast<std::ptrdiff_t>(skip), y2.end());
  const std::size_t seg = 32768;  // 8 s: 0.125 Hz resolution
  const FrfEstimate e11 = h1_estimate(u, a1, fs, seg), e21 = h1_estimate(u, a2, fs, seg);
  ASSERT_GT(e11.segments, 80);
  double worst11 = 0.0, worst12 = 0.0;
  int checked = 0;
  for (std::size_t k = 0; k < e11.f_hz.size(); ++k) {
    const double f = e11.f_hz[k];
    if (f < 1.0 || f > 50.0) continue;
    const auto an = analytic::paper_eq11(p.tables[0], *p.lumped, p.tvc, testing::jw(f));
    worst11 = std::max(worst11, std::abs(db(e11.h[k]) - db(an.h11)));
    worst12 = std::max(worst12, std::abs(db(e21.h[k]) - db(an.h12)));  // H12 = H21 (paper's u1 -> a2)
    ++checked;
  }
  EXPECT_GT(checked, 350);
  std::printf("H1 vs analytic, 1-50 Hz: worst |dB error| H11 %.3f, H12 %.3f over %d bins\n", worst11, worst12, checked);
  EXPECT_LT(worst11, 0.5);
  EXPECT_LT(worst12, 0.5);
}

TEST(TimeView, InnerLoopAllocatesNothingPerTick) {
  // Two tables (the dense step) and sixteen (the structured step of zoh_step.hpp), and two
  // black-box tables with a fractional command delay, a compliance and a modal specimen's
  // logged points (core/lti_table.hpp).
  const std::vector<std::string> transfer{
      "table.model=transfer", "table.transfer.pole_pairs=[[14.0, 0.6]]", "table.delay_s=0.0043",
      "table.compliance.num=[1.0]", "table.compliance.den=[6000.0, 2.0e5, 4.0e7]", "specimen.model=modal",
      "specimen.attached_to=[\"table1\"]", "specimen.total_mass_kg=3000.0", "specimen.modal_frequencies_hz=[3.1]",
      "specimen.modal_damping_ratios=[0.03]", "specimen.modal_masses_kg=[3000.0]", "specimen.outputs=[\"top\"]",
      "specimen.modal_residues=[[1.2]]"};
  for (const char* tables : {"array.tables=2", "array.tables=16", "transfer"})
    for (bool nonlinear : {false, true}) {
      const bool lti = std::string(tables) == "transfer";
      if (lti && nonlinear) continue;  // a black box has no valve
      const ModelParams p = lti ? model_with(transfer) : model_with({tables});
      SimulationOptions o;
      o.valve_flow_nonlinearity = nonlinear;
      o.sensor_noise = true;
      o.adc_bits = 16;
      o.delay_samples = 1;
      Simulator sim(p, o);
      auto count = [&](std::size_t n) {
        const Reference r = testing::sine_reference(5.0, o.sample_rate_hz, n);
        TimeHistory log;
        (void)sim.run(std::span<const Reference>(&r, 1), &log);  // warm: sizes the log once
        return allocations_during([&] { (void)sim.run(std::span<const Reference>(&r, 1), &log); });
      };
      const long few = count(100), many = count(20000);
      EXPECT_EQ(few, many) << "allocations grow with the number of ticks (" << tables << ", nonlinear = " << nonlinear
                           << ")";
    }
}

TEST(TimeView, DivergingRunStopsWithStatusAndTimeAndKeepsItsSamples) {
  // The loop is unstable with this much acceleration feedback (see test_tvc).
  ModelParams p = model_with({"tvc.ka_fb_s2_per_m=0.05"});
  Simulator sim(p, SimulationOptions{});
  const Reference r = testing::sine_reference(2.0, 4096.0, 4096 * 30);
  TimeHistory log;
  const RunReport rep = sim.run(std::span<const Reference>(&r, 1), &log);
  EXPECT_EQ(rep.status, RunStatus::kDiverged);
  EXPECT_GT(rep.stopped_at_s, 0.0);
  EXPECT_LT(rep.stopped_at_s, 30.0);
  EXPECT_EQ(log.samples, rep.samples);
  EXPECT_NEAR(static_cast<double>(rep.samples) / 4096.0, rep.stopped_at_s, 1.0 / 4096.0 + 1e-12);
  EXPECT_NE(rep.message.find("diverged at t = "), std::string::npos) << rep.message;
  EXPECT_TRUE(std::isfinite(log.data(static_cast<Eigen::Index>(rep.samples) - 2, 2)));
}

// The check before a run against the run itself: the digital loop's poles say unstable
// exactly when the run diverges (a long computational delay, too much acceleration
// feedback), stable when it does not. The continuous loop is stable in the delay cases.
TEST(TimeView, DigitalStabilityCheckAgreesWithTheRun) {
  struct Case {
    std::string set;
    int delay;
  };
  for (const Case& c : {Case{"tvc.kd_fb_per_m=8.9167", 2}, Case{"tvc.kd_fb_per_m=8.9167", 40},
                        Case{"tvc.ka_fb_s2_per_m=0.05", 1}, Case{"specimen.model=none", 25}}) {
    const ModelParams p = model_with({c.set});
    SimulationOptions o;
    o.delay_samples = c.delay;
    Simulator sim(p, o);
    bool refused = false;
    try {
      sim.require_digital_stable();
    } catch (const UnstableLoopError& e) {
      refused = true;
      EXPECT_NE(std::string(e.what()).find("unstable digital loop at 4096 Hz with a " + std::to_string(c.delay) +
                                           "-sample delay"),
                std::string::npos)
          << e.what();
    }
    const Reference r = testing::sine_reference(2.0, 4096.0, 4096 * 30);
    TimeHistory log;
    const RunReport rep = sim.run(std::span<const Reference>(&r, 1), &log);
    EXPECT_EQ(refused, rep.status == RunStatus::kDiverged) << c.set << ", delay " << c.delay << ": " << rep.message;
  }
}

// As the sample period shrinks, the digital loop's poles z map to the continuous loop's,
// ln(z) fs -> lambda, the error halving with the period (the hold's half-period lag).
TEST(TimeView, DigitalLoopPolesApproachTheContinuousOnes) {
  const ModelParams p = model_with();
  const Eigen::VectorXcd cont = build_closed_loop(p).loop_poles;
  auto worst_error = [&](double fs) {
    SimulationOptions o;
    o.sample_rate_hz = fs;
    o.delay_samples = 0;
    const Eigen::VectorXcd z = Simulator(p, o).digital_loop_poles();
    EXPECT_EQ(z.size(), cont.size());
    double worst = 0.0;
    for (const auto& lambda : cont) {
      double best = 1e300;
      for (const auto& zk : z) best = std::min(best, std::abs(std::log(zk) * fs - lambda));
      worst = std::max(worst, best / std::abs(lambda));
    }
    return worst;
  };
  const double e2 = worst_error(2048.0), e4 = worst_error(4096.0), e8 = worst_error(8192.0);
  std::printf("worst relative pole error: %.3g at 2048 Hz, %.3g at 4096 Hz, %.3g at 8192 Hz\n", e2, e4, e8);
  EXPECT_NEAR(e4 / e2, 0.5, 0.1);
  EXPECT_NEAR(e8 / e4, 0.5, 0.1);
}

TEST(TimeView, StrokeInterlockTripsAndSaysWhere) {
  SimulationOptions o;
  o.stroke_limit = true;
  o.stroke_m = 0.01;
  Simulator sim(model_with(), o);
  const Reference r = testing::sine_reference(1.0, 4096.0, 4096 * 5, 2.0);  // 2 m/s^2 at 1 Hz: 5 cm
  TimeHistory log;
  const RunReport rep = sim.run(std::span<const Reference>(&r, 1), &log);
  EXPECT_EQ(rep.status, RunStatus::kInterlock);
  EXPECT_NE(rep.message.find("beyond its stroke of 0.01 m"), std::string::npos) << rep.message;
}

TEST(TimeView, DriveSaturationIsCountedAndBoundsTheDrive) {
  SimulationOptions o;
  o.drive_saturation = true;
  o.drive_limit = 0.01;
  Simulator sim(model_with(), o);
  const Reference r = testing::sine_reference(5.0, 4096.0, 4096 * 2, 3.0);
  TimeHistory log;
  const RunReport rep = sim.run(std::span<const Reference>(&r, 1), &log);
  EXPECT_EQ(rep.status, RunStatus::kSaturated);
  EXPECT_GT(rep.saturated_samples, 100u);
  for (double u : log.channel("table1.drive")) EXPECT_LE(std::abs(u), 0.01 + 1e-15);
}

TEST(TimeView, SensorNoiseIsSeededAndAdcQuantizes) {
  SimulationOptions o;
  o.sensor_noise = true;
  o.adc_bits = 12;
  const Reference r = testing::sine_reference(5.0, 4096.0, 4096);
  auto run = [&](std::uint64_t seed) {
    o.seed = seed;
    Simulator sim(model_with(), o);
    TimeHistory log;
    (void)sim.run(std::span<const Reference>(&r, 1), &log);
    return log.channel("table1.measured_acceleration_m_s2");
  };
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  const double lsb = 2.0 * o.adc_range_acceleration_m_s2 / 4096.0;
  for (double v : a) EXPECT_NEAR(std::remainder(v, lsb), 0.0, 1e-12);
}

// Relative peak difference of table 1's acceleration between the exact linear step and
// the RK4 path with the square-root valve law at supply pressure ps.
double nonlinear_vs_linear(double amplitude, double ps) {
  const ModelParams p = model_with();
  SimulationOptions lin, nl;
  nl.valve_flow_nonlinearity = true;
  nl.supply_pressure_pa = ps;
  const Reference r = testing::sine_reference(5.0, 4096.0, 4096 * 3, amplitude);
  TimeHistory a, b;
  Simulator s1(p, lin), s2(p, nl);
  (void)s1.run(std::span<const Reference>(&r, 1), &a);
  (void)s2.run(std::span<const Reference>(&r, 1), &b);
  const auto x = a.channel("table1.acceleration_m_s2"), y = b.channel("table1.acceleration_m_s2");
  double e = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) e = std::max(e, std::abs(x[k] - y[k]));
  return e / amplitude;
}

TEST(TimeView, Rk4PathEqualsTheExactStepWhenTheValveLawIsLinear) {
  // With an enormous supply pressure the square-root law is linear: what is left is the
  // RK4 error against the matrix exponential.
  EXPECT_LT(nonlinear_vs_linear(1.0, 1e18), 1e-6);
}

TEST(TimeView, ValveFlowNonlinearityGrowsInProportionToTheLoad) {
  // sqrt(1 - p/P_s) - 1 ~ -p / 2 P_s: the relative effect is first order in the load pressure.
  const double small = nonlinear_vs_linear(0.1, 21e6), large = nonlinear_vs_linear(1.0, 21e6);
  EXPECT_GT(large, 1e-3);
  EXPECT_NEAR(large / small, 10.0, 3.0);
}

}  // namespace
}  // namespace shakearray
