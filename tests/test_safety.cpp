// Safety in the time view: sensor faults (exact, on a known signal), interlocks and their
// actions (against the same run without the stop), the compensator fallback's rule (each
// branch on signals of known consistency), and no false alarm on the paper's runs.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "shakearray/experiments/runs/alloc_counter.hpp"
#include "shakearray/compensators/ffc.hpp"
#include "shakearray/compensators/framework/fallback.hpp"
#include "shakearray/core/config.hpp"
#include "shakearray/core/loop_signals.hpp"
#include "shakearray/core/safety.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

constexpr double kFs = 4096.0;

SensorFault fault_on(LoopSignal sensor, FaultType type, double onset_s, double duration_s = 0.0) {
  SensorFault f;
  f.name = "f";
  f.table = 1;
  f.sensor = sensor;
  f.type = type;
  f.onset_s = onset_s;
  f.duration_s = duration_s;
  return f;
}

// The measurements of one table through a fault, tick by tick, from a clean y(k) = 1 + k/1000.
std::vector<double> through(const SensorFault& f, std::size_t ticks, LoopSignal read = LoopSignal::kCount) {
  FaultInjector inj(std::span<const SensorFault>(&f, 1), 1, kFs);
  const double area[] = {0.011};
  std::vector<double> out;
  const Eigen::Index at = measurement_index(0, read == LoopSignal::kCount ? f.sensor : read);
  for (std::size_t k = 0; k < ticks; ++k) {
    Eigen::VectorXd m = Eigen::VectorXd::Constant(kMeasurementsPerTable, 1.0 + static_cast<double>(k) / 1000.0);
    inj.apply(k, m, area);
    out.push_back(m(at));
  }
  return out;
}

double clean(std::size_t k) { return 1.0 + static_cast<double>(k) / 1000.0; }

TEST(Faults, EachTypeChangesTheSignalAsStated) {
  const std::size_t n = 4096, on = 1024, off = 2048;  // onset 0.25 s, for 0.25 s
  const auto acc = LoopSignal::kMeasuredAcceleration;
  {
    const auto y = through(fault_on(acc, FaultType::kDropout, 0.25, 0.25), n);
    for (std::size_t k = 0; k < n; ++k)
      EXPECT_EQ(y[k], k >= on && k < off ? clean(on - 1) : clean(k)) << k;  // held, then back
  }
  {
    SensorFault f = fault_on(acc, FaultType::kDropout, 0.25);
    f.zero = true;
    const auto y = through(f, n);
    for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(y[k], k >= on ? 0.0 : clean(k)) << k;
  }
  {
    SensorFault f = fault_on(acc, FaultType::kStuck, 0.25);
    f.value = -7.5;
    const auto y = through(f, n);
    for (std::size_t k = on; k < n; ++k) ASSERT_EQ(y[k], -7.5);
  }
  {
    SensorFault f = fault_on(acc, FaultType::kDrift, 0.25);
    f.rate = 2.0;  // m/s^2 per s
    const auto y = through(f, n);
    for (std::size_t k = 0; k < n; ++k)
      EXPECT_DOUBLE_EQ(y[k], clean(k) + (k >= on ? 2.0 * static_cast<double>(k - on) / kFs : 0.0)) << k;
  }
  {
    SensorFault f = fault_on(acc, FaultType::kGain, 0.25);
    f.rate = 0.5;  // per s
    const auto y = through(f, n);
    for (std::size_t k = 0; k < n; ++k)
      EXPECT_DOUBLE_EQ(y[k], clean(k) * (k >= on ? 1.0 + 0.5 * static_cast<double>(k - on) / kFs : 1.0)) << k;
  }
}

TEST(Faults, SpikesAndNoiseAreSeededWithTheirStatedStatistics) {
  const std::size_t n = static_cast<std::size_t>(200.0 * kFs);
  SensorFault f = fault_on(LoopSignal::kMeasuredVelocity, FaultType::kSpikes, 10.0);
  f.amplitude = 0.3;
  f.spike_rate_hz = 5.0;
  f.seed = 7;
  const auto y = through(f, n);
  std::size_t spikes = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double d = y[k] - clean(k);
    if (k < 10 * 4096) {
      ASSERT_EQ(d, 0.0);
    }
    if (d == 0.0) continue;
    ASSERT_NEAR(std::abs(d), 0.3, 1e-12) << k;
    ++spikes;
  }
  // Poisson: 190 s at 5 per second, 950 expected, sd 31
  EXPECT_NEAR(static_cast<double>(spikes), 950.0, 4.0 * std::sqrt(950.0));
  EXPECT_EQ(through(f, n), y);  // the same seed, the same spikes
  f.seed = 8;
  EXPECT_NE(through(f, n), y);

  SensorFault b = fault_on(LoopSignal::kMeasuredAcceleration, FaultType::kNoise, 1.0, 50.0);
  b.amplitude = 2.0;
  const auto z = through(b, static_cast<std::size_t>(60.0 * kFs));
  double ss = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < z.size(); ++k) {
    const double d = z[k] - clean(k);
    if (k < 4096 || k >= 51 * 4096) {
      ASSERT_EQ(d, 0.0) << k;
    } else {
      ss += d * d;
      ++count;
    }
  }
  // The sample standard deviation of 204800 draws: within 1 % of 2.
  EXPECT_NEAR(std::sqrt(ss / static_cast<double>(count)), 2.0, 0.02);
}

TEST(Faults, ADeltaPFaultReachesTheForceSignal) {
  SensorFault f = fault_on(LoopSignal::kMeasuredDeltaP, FaultType::kStuck, 0.0);
  f.value = 5e6;
  const auto force = through(f, 10, LoopSignal::kMeasuredForce);
  for (double v : force) EXPECT_DOUBLE_EQ(v, 0.011 * 5e6);
}

// A sine run of two tables, with the given safety options.
struct SineRun {
  RunReport report;
  TimeHistory log;
};
SineRun sine_run(const SafetyOptions& safety, double seconds = 4.0) {
  const ModelParams m = Config().model();
  SimulationOptions o;
  o.safety = safety;
  Simulator sim(m, o);
  const Reference r = testing::sine_reference(2.0, kFs, static_cast<std::size_t>(seconds * kFs), 3.0);
  SineRun out;
  out.report = sim.run(std::span<const Reference>(&r, 1), &out.log);
  return out;
}

InterlockLimit velocity_limit(InterlockAction action) {
  InterlockLimit l;
  l.name = "vel";
  l.signal = InterlockSignal::kVelocity;
  l.limit = 0.2;  // the 2 Hz, 3 m/s^2 sine moves at up to 0.24 m/s
  l.action = action;
  return l;
}

TEST(Interlocks, IndicateRecordsTheTripAndChangesNothing) {
  const SineRun free = sine_run({});
  SafetyOptions s;
  s.interlocks.push_back(velocity_limit(InterlockAction::kIndicate));
  const SineRun watched = sine_run(s);
  EXPECT_EQ(watched.report.status, RunStatus::kOk);
  EXPECT_EQ(watched.report.samples, free.report.samples);
  EXPECT_EQ(watched.log.data, free.log.data);
  ASSERT_EQ(watched.report.events.size(), 2u);  // once per table
  for (const SafetyEvent& e : watched.report.events) {
    EXPECT_EQ(e.kind, SafetyEvent::Kind::kInterlock);
    EXPECT_GT(std::abs(e.value), 0.2);
    EXPECT_EQ(e.limit, 0.2);
    EXPECT_EQ(e.detail, "indicate");
    EXPECT_GT(e.t_s, 0.0);
  }
}

TEST(Interlocks, AStopRampsTheDriveToZeroAndEndsTheRunAfterItAsStated) {
  SafetyOptions ind;
  ind.interlocks.push_back(velocity_limit(InterlockAction::kIndicate));
  const SineRun ref = sine_run(ind);
  const auto trip = static_cast<std::size_t>(std::llround(ref.report.events.front().t_s * kFs));
  const Eigen::Index drive = ref.log.column("table1.drive");
  for (const InterlockAction action : {InterlockAction::kControlledStop, InterlockAction::kImmediateStop}) {
    SafetyOptions s;
    s.interlocks.push_back(velocity_limit(action));
    s.stop_ramp_s = 0.25;
    s.after_stop_s = 0.125;
    const SineRun run = sine_run(s);
    EXPECT_EQ(run.report.status, RunStatus::kInterlock);
    EXPECT_NE(run.report.message.find("interlock 'vel' tripped"), std::string::npos) << run.report.message;
    const std::size_t ramp = action == InterlockAction::kControlledStop ? 1024 : 1;
    const std::size_t zero = trip + ramp - 1;
    // The run ends after_stop_s after the drive reached zero, and keeps every row up to then.
    EXPECT_EQ(run.report.samples, zero + 512 + 1);
    for (std::size_t k = 0; k < trip; ++k)
      ASSERT_EQ(run.log.data(static_cast<Eigen::Index>(k), drive), ref.log.data(static_cast<Eigen::Index>(k), drive));
    if (action == InterlockAction::kControlledStop) {
      // The tripping tick's drive is the free run's times the ramp's first step, 1 - 1/1024.
      EXPECT_DOUBLE_EQ(run.log.data(static_cast<Eigen::Index>(trip), drive),
                       ref.log.data(static_cast<Eigen::Index>(trip), drive) * (1.0 - 1.0 / 1024.0));
      EXPECT_NE(run.log.data(static_cast<Eigen::Index>(zero - 1), drive), 0.0);
    }
    for (std::size_t k = zero; k < run.report.samples; ++k)
      ASSERT_EQ(run.log.data(static_cast<Eigen::Index>(k), drive), 0.0) << k;
  }
}

TEST(Interlocks, AStuckDisplacementSensorTripsTheStrokeLimitAtItsOnset) {
  SafetyOptions s;
  InterlockLimit l;
  l.name = "stroke";
  l.signal = InterlockSignal::kStroke;
  l.limit = 0.2;
  l.action = InterlockAction::kImmediateStop;
  l.table = 2;
  s.interlocks.push_back(l);
  SensorFault f = fault_on(LoopSignal::kMeasuredDisplacement, FaultType::kStuck, 1.0);
  f.table = 2;
  f.value = 0.21;
  s.faults.push_back(f);
  const SineRun run = sine_run(s);
  EXPECT_EQ(run.report.status, RunStatus::kInterlock);
  ASSERT_EQ(run.report.events.size(), 2u);
  EXPECT_EQ(run.report.events[0].kind, SafetyEvent::Kind::kFault);
  EXPECT_EQ(run.report.events[1].kind, SafetyEvent::Kind::kInterlock);
  for (const SafetyEvent& e : run.report.events) {
    EXPECT_DOUBLE_EQ(e.t_s, 1.0);
    EXPECT_EQ(e.table, 2);
  }
  EXPECT_EQ(run.report.events[1].value, 0.21);
}

TEST(Interlocks, DriveForceDeltaPAndTrackingErrorLimitsTrip) {
  for (const InterlockSignal sig : {InterlockSignal::kDrive, InterlockSignal::kForce, InterlockSignal::kDeltaP,
                                    InterlockSignal::kTrackingError, InterlockSignal::kAcceleration}) {
    SafetyOptions s;
    InterlockLimit l;
    l.name = std::string(to_string(sig));
    l.signal = sig;
    l.limit = 1e-9;  // every signal exceeds it once the table moves
    l.table = 1;
    s.interlocks.push_back(l);
    const SineRun run = sine_run(s);
    ASSERT_EQ(run.report.events.size(), 1u) << l.name;
    EXPECT_GT(std::abs(run.report.events[0].value), 1e-9);
    EXPECT_LT(run.report.events[0].t_s, 0.01) << l.name;
  }
}

// Faults of every type, interlocks on every signal and a guarded FFC: the loop still
// allocates nothing a tick (what a run allocates does not grow with its length). Every
// fault begins and every limit trips in the first ticks, so that both runs have the same events.
TEST(Interlocks, TheLoopWithFaultsInterlocksAndAGuardAllocatesNothingPerTick) {
  const ModelParams m = Config().model();
  SimulationOptions o;
  o.sensor_noise = true;
  const LoopSignal sensors[] = {LoopSignal::kMeasuredAcceleration, LoopSignal::kMeasuredDeltaP,
                                LoopSignal::kMeasuredVelocity,     LoopSignal::kMeasuredForce,
                                LoopSignal::kMeasuredDisplacement, LoopSignal::kMeasuredAcceleration};
  int n = 0;
  for (const FaultType type : {FaultType::kDropout, FaultType::kStuck, FaultType::kSpikes, FaultType::kDrift,
                               FaultType::kGain, FaultType::kNoise}) {
    SensorFault f = fault_on(sensors[n], type, 0.0);
    f.name = "f" + std::to_string(n++);
    f.table = 2;
    f.amplitude = 1e-6;
    f.spike_rate_hz = 50.0;
    f.rate = 1e-6;
    o.safety.faults.push_back(f);
  }
  for (const InterlockSignal sig :
       {InterlockSignal::kStroke, InterlockSignal::kVelocity, InterlockSignal::kAcceleration, InterlockSignal::kForce,
        InterlockSignal::kDeltaP, InterlockSignal::kDrive, InterlockSignal::kTrackingError}) {
    InterlockLimit l;
    l.name = std::string(to_string(sig));
    l.signal = sig;
    l.limit = 1e-12;
    o.safety.interlocks.push_back(l);
  }
  FfcParams fp;
  auto guarded = std::make_unique<GuardedCompensator>(std::make_unique<ForceFeedbackCompensator>(m, fp, kFs),
                                                      FallbackRule{}, guard_limits(m, o), 2, kFs);
  Simulator sim(m, o, std::move(guarded));
  auto count = [&](std::size_t ticks) {
    const Reference r = testing::sine_reference(5.0, kFs, ticks);
    TimeHistory log;
    (void)sim.run(std::span<const Reference>(&r, 1), &log);
    return allocations_during([&] { (void)sim.run(std::span<const Reference>(&r, 1), &log); });
  };
  const long few = count(1000), many = count(40000);
  EXPECT_EQ(few, many);
}

TEST(SafetyConfig, InterlocksAndFaultsAreReadFromNamedTablesAndCheckedByName) {
  Config c;
  c.set("interlock.v.signal=\"velocity\"");
  c.set("interlock.v.limit=0.5");
  c.set("interlock.v.action=\"controlled_stop\"");
  c.set("fault.acc.sensor=\"acceleration\"");
  c.set("fault.acc.type=\"dropout\"");
  c.set("fault.acc.mode=\"zero\"");
  c.set("fault.acc.onset_s=3");
  const SafetyOptions s = c.simulation_options().safety;
  ASSERT_EQ(s.interlocks.size(), 1u);
  EXPECT_EQ(s.interlocks[0].action, InterlockAction::kControlledStop);
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_TRUE(s.faults[0].zero);
  EXPECT_EQ(s.faults[0].onset_s, 3.0);
  EXPECT_EQ(c.resolved_json()["safety"]["faults"][0]["type"], "dropout");
  auto refused = [](const std::vector<std::string>& sets, const std::string& says) {
    Config bad;
    for (const auto& a : sets) bad.set(a);
    try {
      (void)bad.simulation_options();
      ADD_FAILURE() << "accepted: " << sets.back();
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused({"interlock.v.signal=\"speed\"", "interlock.v.limit=1"}, "is not a known interlock signal");
  refused({"interlock.v.signal=\"velocity\"", "interlock.v.limt=1"}, "interlock.v.limt");
  refused({"interlock.v.signal=\"velocity\"", "interlock.v.limit=-1"}, "interlock.v.limit = -1 must be > 0");
  refused({"fault.f.sensor=\"acceleration\"", "fault.f.type=\"stuck\""}, "value is required");
  refused({"fault.f.sensor=\"acceleration\"", "fault.f.type=\"drift\"", "fault.f.table=3"},
          "fault.f.table = 3 must be in [1, 2]");
  refused({"fault.f.sensor=\"accel\"", "fault.f.type=\"drift\""}, "is not a known sensor");
  refused({"safety.fallback_consistency_rel=1.5"}, "fallback_consistency_rel");
}

// --- The fallback's rule, on signals of known consistency ------------------------------

// A compensator that outputs 1 on every table and counts its steps.
class Constant final : public Compensator {
 public:
  explicit Constant(std::vector<std::string> reads) : reads_(std::move(reads)) {}
  std::string_view name() const noexcept override { return "constant"; }
  void reset() noexcept override { steps = 0; }
  void step(const LoopSignals&, std::span<double> d) noexcept override {
    ++steps;
    for (double& x : d) x = 1.0;
  }
  std::vector<std::string> required_signals() const override { return reads_; }
  long steps = 0;

 private:
  std::vector<std::string> reads_;
};

struct GuardRun {
  std::vector<double> correction;  // table 1's
  long inner_steps = 0;
  std::vector<CompensatorEvent> events;
};

// Two tables; table 1 moves as a = A sin(w t), v = -A cos(w t)/w (consistent), its
// reference a_r the same; `tamper` may change the signals of tick k.
template <class Tamper>
GuardRun guarded(std::vector<std::string> reads, std::size_t ticks, Tamper tamper, FallbackRule rule = {}) {
  const ModelParams m = Config().model();
  SimulationOptions o;
  auto inner = std::make_unique<Constant>(reads);
  Constant* c = inner.get();
  GuardedCompensator g(std::move(inner), rule, guard_limits(m, o), 2, kFs);
  g.reset();
  std::vector<double> values(2 * kLoopSignalsPerTable, 0.0), drive(2, 0.0);
  GuardRun out;
  const double w = 2.0 * std::numbers::pi * 3.0, A = 2.0;
  for (std::size_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) / kFs;
    for (int i = 0; i < 2; ++i) {
      values[loop_signal_index(i, LoopSignal::kReferenceAcceleration)] = A * std::sin(w * t);
      values[loop_signal_index(i, LoopSignal::kMeasuredAcceleration)] = A * std::sin(w * t);
      values[loop_signal_index(i, LoopSignal::kMeasuredVelocity)] = -A * std::cos(w * t) / w;
      values[loop_signal_index(i, LoopSignal::kMeasuredDisplacement)] = -A * std::sin(w * t) / (w * w);
      values[loop_signal_index(i, LoopSignal::kMeasuredDeltaP)] = 3e6 * std::sin(w * t + 0.3);
      values[loop_signal_index(i, LoopSignal::kMeasuredForce)] = 0.011 * 3e6 * std::sin(w * t + 0.3);
    }
    tamper(k, values);
    g.step(LoopSignals{2, t, 1.0 / kFs, values}, drive);
    out.correction.push_back(drive[0]);
  }
  out.inner_steps = c->steps;
  out.events = g.events();
  return out;
}

const std::vector<std::string> kFfcReads{"measured_acceleration", "measured_delta_p"};

TEST(Fallback, ConsistentSignalsNeverTriggerIt) {
  const GuardRun r = guarded(kFfcReads, 20 * 4096, [](std::size_t, std::vector<double>&) {});
  EXPECT_TRUE(r.events.empty());
  EXPECT_EQ(r.inner_steps, 20 * 4096);
  // A 26 % gain error on the acceleration (alpha) passes, 0.35 / 1.35 being the bound.
  const GuardRun alpha = guarded(kFfcReads, 4 * 4096, [](std::size_t, std::vector<double>& v) {
    v[loop_signal_index(0, LoopSignal::kMeasuredAcceleration)] *= 0.75;
  });
  EXPECT_TRUE(alpha.events.empty());
}

void expect_fallback(const GuardRun& r, std::size_t at, const std::string& rule, const std::string& signal) {
  ASSERT_EQ(r.events.size(), 1u) << rule;
  EXPECT_DOUBLE_EQ(r.events[0].t_s, static_cast<double>(at) / kFs) << rule;
  EXPECT_EQ(r.events[0].rule, rule);
  EXPECT_EQ(r.events[0].signal, signal);
  EXPECT_EQ(r.events[0].table, 1);
  // Not stepped from the tick of detection on; the last correction (1) ramped out over
  // fallback_ramp_s = 0.05 s (205 ticks), then zero.
  EXPECT_EQ(r.inner_steps, static_cast<long>(at));
  const long long R = std::llround(0.05 * kFs);
  for (long long s = 0; s < R; ++s)
    ASSERT_DOUBLE_EQ(r.correction[at + static_cast<std::size_t>(s)], 1.0 - static_cast<double>(s + 1) / (R + 1.0));
  for (std::size_t k = at + static_cast<std::size_t>(R); k < r.correction.size(); ++k) ASSERT_EQ(r.correction[k], 0.0);
}

TEST(Fallback, EachRuleDetectsWhatItStates) {
  const std::size_t n = 3 * 4096, at = 4096;
  const auto acc = loop_signal_index(0, LoopSignal::kMeasuredAcceleration);
  const auto dp = loop_signal_index(0, LoopSignal::kMeasuredDeltaP);
  // range: beyond 0.99 of the accelerometer's full scale (20 m/s^2)
  expect_fallback(guarded(kFfcReads, n,
                          [&](std::size_t k, std::vector<double>& v) {
                            if (k == at) v[acc] = 19.9;
                          }),
                  at, "beyond its full scale", "measured_acceleration");
  expect_fallback(guarded(kFfcReads, n,
                          [&](std::size_t k, std::vector<double>& v) {
                            if (k == at) v[dp] = NAN;
                          }),
                  at, "beyond its full scale", "measured_delta_p");
  // jump: a 12 m/s^2 spike, more than 4e4 m/s^3 for one tick (9.8 m/s^2)
  expect_fallback(guarded(kFfcReads, n,
                          [&](std::size_t k, std::vector<double>& v) {
                            if (k == at) v[acc] += 12.0;
                          }),
                  at, "jumped", "measured_acceleration");
  // frozen: delta-P held from `at` on, the reference moving: detected fallback_frozen_s
  // (82 ticks) later
  double held = 0.0;
  expect_fallback(guarded(kFfcReads, n,
                          [&](std::size_t k, std::vector<double>& v) {
                            if (k == at) held = v[dp];
                            if (k >= at) v[dp] = held;
                          }),
                  at + 82, "frozen", "measured_delta_p");
  // ... but not while the reference rests too
  EXPECT_TRUE(guarded(kFfcReads, n, [&](std::size_t k, std::vector<double>& v) {
                if (k >= at) {
                  v[dp] = 5.0;
                  v[loop_signal_index(0, LoopSignal::kReferenceAcceleration)] = 0.0;
                }
              }).events.empty());
  // force jump: a delta-P spike well below the hydraulic jump bound that moves F = M_T a - A_p p
  // by 1.5 times the specimen's bound in one tick
  {
    const GuardLimits lim = guard_limits(Config().model(), SimulationOptions{});
    const double spike = 1.5 * lim.force_jump[0] / lim.area[0];
    ASSERT_LT(spike, lim.jump[3]);  // not the delta-P jump rule's
    expect_fallback(guarded(kFfcReads, n,
                            [&](std::size_t k, std::vector<double>& v) {
                              if (k == at) v[dp] += spike;
                            }),
                    at, "moved the interaction force faster than the specimen can", "measured_delta_p");
    // ... and half of it passes
    EXPECT_TRUE(guarded(kFfcReads, n, [&](std::size_t k, std::vector<double>& v) {
                  if (k == at) v[dp] += 0.5 * lim.force_jump[0] / lim.area[0];
                }).events.empty());
  }
  // inconsistent: a 1 m/s^2 offset on the acceleration (no jump of 9.8): the window's r grows
  // by T per tick; it exceeds 2e-3 m/s + 0.35 T sum|a| within the window
  const GuardRun off = guarded(kFfcReads, n, [&](std::size_t k, std::vector<double>& v) {
    if (k >= at) v[acc] += 1.0;
  });
  ASSERT_EQ(off.events.size(), 1u);
  EXPECT_EQ(off.events[0].rule, "inconsistent with the velocity");
  EXPECT_GT(off.events[0].t_s, static_cast<double>(at) / kFs);
  EXPECT_LT(off.events[0].t_s, static_cast<double>(at + 41) / kFs);
  // A compensator that reads neither acceleration nor velocity is not judged on them.
  EXPECT_TRUE(guarded({"measured_delta_p"}, n, [&](std::size_t k, std::vector<double>& v) {
                if (k >= at) v[acc] += 1.0;
              }).events.empty());
}

// The configured FFC on the paper's El Centro run, with and without sensor noise: the rule
// must never fire on healthy sensors; and it must fire on a failed accelerometer.
TEST(Fallback, NoFalseAlarmOnThePaperRunAndDetectionOfAFailedAccelerometer) {
  for (const char* noise : {"false", "true"}) {
    Config c;
    c.set("compensator.name=ffc");
    c.set(std::string("simulate.sensor_noise=") + noise);
    const SimulationRun run = run_simulation(c);
    EXPECT_EQ(run.report.status, RunStatus::kOk);
    EXPECT_TRUE(run.report.events.empty()) << run.report.events.front().describe();
  }
  for (const char* type : {"dropout", "stuck", "spikes", "drift", "gain", "noise"}) {
    Config c;
    c.set("compensator.name=ffc");
    c.set("fault.acc.sensor=\"acceleration\"");
    c.set(std::string("fault.acc.type=\"") + type + "\"");
    c.set("fault.acc.onset_s=10");
    c.set("fault.acc.value=0.0");
    // For 5 s: spikes above the slew bound; noise of 3 m/s^2; a drift of 2 m/s^2 per s; a
    // gain error growing 50 % per s. (TVC reads the accelerometer too: a gain error left to
    // grow without end takes TVC's own loop unstable, which no compensator fallback prevents.)
    c.set("fault.acc.duration_s=5.0");
    c.set(std::string("fault.acc.amplitude=") + (std::string(type) == "spikes" ? "15.0" : "3.0"));
    c.set("fault.acc.spike_rate_hz=2.0");
    c.set(std::string("fault.acc.rate=") + (std::string(type) == "gain" ? "0.5" : "2.0"));
    const SimulationRun run = run_simulation(c);
    EXPECT_NE(run.report.status, RunStatus::kDiverged) << type;
    double fallback = -1.0;
    for (const SafetyEvent& e : run.report.events)
      if (e.kind == SafetyEvent::Kind::kFallback) fallback = e.t_s;
    // The rule's own bounds: a gain error g is seen once g > rel / (1 - rel) = 0.54 (0.5 per
    // second: 1.08 s after the onset), a drift once its offset over the 10 ms window exceeds
    // 2e-3 m/s (0.2 m/s^2: 0.1 s); the rest at once or within the frozen time.
    const std::string t = type;
    const double lo = t == "gain" ? 10.0 + 0.35 / 0.65 / 0.5 : t == "drift" ? 10.1 : 10.0;
    const double hi = t == "gain" ? 15.0 : t == "drift" ? 11.0 : 10.5;
    std::printf("%-8s fell back %.4f s after the onset\n", type, fallback - 10.0);
    EXPECT_GE(fallback, lo) << type;
    EXPECT_LT(fallback, hi) << type;
  }
}

}  // namespace
}  // namespace shakearray
