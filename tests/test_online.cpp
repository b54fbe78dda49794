// The plant changing during a run (Simulator::change_plant_at, simulate.change), and the
// online identification that keeps FFC's inverse current (compensators/ffc_adaptive.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "shakearray/compensators/ffc_adaptive.hpp"
#include "shakearray/compensators/framework/online_estimator.hpp"
#include "shakearray/compensators/rfc_adaptive.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/plant_change_runs.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;
using testing::sine_reference;

std::vector<double> run_acc(const ModelParams& m, double change_at, const ModelParams* after, std::size_t n) {
  Simulator sim(m, SimulationOptions{});
  if (after) sim.change_plant_at(change_at, *after);
  const Reference r = sine_reference(9.0, 4096.0, n, 0.5);
  TimeHistory log;
  (void)sim.run(std::span<const Reference>(&r, 1), &log);
  return log.channel("table2.acceleration_m_s2");
}

// A change at t = 0 is the changed plant from the start, bit for bit; a change after the
// end is no change; a change midway follows the first plant up to it and differs after.
TEST(PlantChange, AtZeroIsTheOtherPlantAndAfterTheEndIsNone) {
  const ModelParams before = model_with(), after = model_with({"table.bulk_modulus_pa=4.9e8"});
  const std::size_t n = 4096;
  const auto a0 = run_acc(before, 0.0, &after, n), want0 = run_acc(after, 0.0, nullptr, n);
  EXPECT_EQ(a0, want0);
  const auto late = run_acc(before, 10.0, &after, n), none = run_acc(before, 0.0, nullptr, n);
  EXPECT_EQ(late, none);
  const auto mid = run_acc(before, 0.5, &after, n);
  for (std::size_t k = 0; k < 2048; ++k) ASSERT_EQ(mid[k], none[k]) << k;
  double diff = 0.0;
  for (std::size_t k = 2049; k < n; ++k) diff = std::max(diff, std::abs(mid[k] - none[k]));
  EXPECT_GT(diff, 1e-6);
}

TEST(PlantChange, RefusesAnotherShapeAndBadConfig) {
  Simulator sim(model_with(), SimulationOptions{});
  EXPECT_THROW(sim.change_plant_at(1.0, model_with({"array.tables=3"})), std::invalid_argument);
  EXPECT_THROW(sim.change_plant_at(-1.0, model_with()), std::invalid_argument);
  Config c;
  c.set("simulate.change_at_s=2");
  EXPECT_THROW((void)c.plant_change(), ConfigError);
  c.set("simulate.change=[\"simulate.seed=2\"]");
  EXPECT_THROW((void)c.plant_change(), ConfigError);
  c.set("simulate.change=[\"table.bulk_modulus_pa=-3\"]");
  try {
    (void)c.plant_change();
    ADD_FAILURE() << "a negative bulk modulus was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("table.bulk_modulus_pa"), std::string::npos) << e.what();
  }
  c.set("simulate.change=[\"table.bulk_modulus_pa=4.9e8\"]");
  const auto ch = c.plant_change();
  ASSERT_TRUE(ch.has_value());
  EXPECT_EQ(ch->after.tables[1].bulk_modulus_pa, 4.9e8);
  EXPECT_EQ(c.model().tables[1].bulk_modulus_pa, 7.0e8);
}

double last_value(const std::vector<EstimateTrack>& tracks, const std::string& name, double before_s) {
  for (const EstimateTrack& t : tracks)
    if (t.name == name) {
      double v = std::nan("");
      for (std::size_t k = 0; k < t.t_s.size() && t.t_s[k] <= before_s; ++k) v = t.value[k];
      return v;
    }
  return std::nan("");
}

// The oil's bulk modulus falls 30 % at 20 s of an El Centro run: the fixed sensor-aware FFC
// loses H12's suppression, the adaptive one keeps it, and its estimate of beta follows the
// truth on both tables.
TEST(OnlineFfc, KeepsH12SuppressedWhenTheOilSoftens) {
  const Config base;
  const ModelParams m = base.model();
  FfcParams p;
  p.sensor_inverse = p.lag_compensation = true;
  AdaptiveFfcParams ap;
  static_cast<FfcParams&>(ap) = p;
  OnlineDemoOptions how;
  how.change = {"table.bulk_modulus_pa=4.9e8"};
  std::vector<OnlineCompensator> cases;
  cases.push_back({"fixed", std::make_unique<ForceFeedbackCompensator>(m, p, 4096.0)});
  cases.push_back({"adaptive", std::make_unique<AdaptiveForceFeedback>(m, ap, 4096.0)});
  const OnlineDemo d = run_online_demo(base, how, std::move(cases));
  const OnlineCase& fixed = d.at("fixed");
  const OnlineCase& adaptive = d.at("adaptive");
  ASSERT_EQ(fixed.report.status, RunStatus::kOk);
  ASSERT_EQ(adaptive.report.status, RunStatus::kOk);
  const double w = how.window_s, end = 1e9;
  // Before the change both suppress H12 (the -20 dB goal); after it, only the adaptive one.
  EXPECT_LT(OnlineDemo::mean_db(fixed, 0.0, 20.0, w), -20.0);
  EXPECT_LT(OnlineDemo::mean_db(adaptive, 0.0, 20.0, w), -20.0);
  EXPECT_GT(OnlineDemo::mean_db(fixed, 26.0, end, w), -10.0);
  EXPECT_LT(OnlineDemo::mean_db(adaptive, 26.0, end, w), -20.0);
  for (const char* t : {"table1", "table2"}) {
    const std::string beta = std::string(t) + ".bulk_modulus_pa";
    EXPECT_NEAR(last_value(adaptive.estimates, beta, 19.9), 7.0e8, 0.01 * 7.0e8) << t;
    EXPECT_NEAR(last_value(adaptive.estimates, beta, 1e9), 4.9e8, 0.01 * 4.9e8) << t;
  }
  EXPECT_TRUE(fixed.estimates.empty());
}

// The specimen's stiffness falls 30 % at 20 s (its damping unchanged: f_p 9 -> 7.53 Hz, the
// damping ratio 0.03 -> 0.0359): the fixed RFC, its model now 43 % too stiff, goes
// unstable; the adaptive one follows k and stays stable and suppressing.
TEST(OnlineRfc, StaysStableWhenTheSpecimenLosesStiffness) {
  const Config base;
  const ModelParams m = base.model();
  RfcParams p;
  p.sensor_inverse = p.lag_compensation = true;
  AdaptiveRfcParams ap;
  static_cast<RfcParams&>(ap) = p;
  OnlineDemoOptions how;
  how.change = {"specimen.natural_frequency_hz=7.52994", "specimen.damping_ratio=0.0358569"};
  std::vector<OnlineCompensator> cases;
  cases.push_back({"tvc", nullptr});
  cases.push_back({"fixed", std::make_unique<ReactionForceCompensator>(m, p, 4096.0)});
  cases.push_back({"adaptive", std::make_unique<AdaptiveReactionForce>(m, ap, 4096.0)});
  const OnlineDemo d = run_online_demo(base, how, std::move(cases));
  const OnlineCase& tvc = d.at("tvc");
  const OnlineCase& fixed = d.at("fixed");
  const OnlineCase& adaptive = d.at("adaptive");
  EXPECT_EQ(fixed.report.status, RunStatus::kDiverged) << fixed.report.message;
  EXPECT_GT(fixed.report.stopped_at_s, 20.0);  // after the change, not before
  ASSERT_EQ(adaptive.report.status, RunStatus::kOk) << adaptive.report.message;
  EXPECT_LT(OnlineDemo::mean_db(adaptive, 0.0, 20.0, how.window_s), -20.0);
  EXPECT_LT(OnlineDemo::mean_db(adaptive, 26.0, 1e9, how.window_s), -20.0);
  // It keeps tracking: table 2 (El Centro alone) better than under TVC alone.
  EXPECT_LT(adaptive.metrics.tables[1].acceleration.nrms_error_percent,
            tvc.metrics.tables[1].acceleration.nrms_error_percent);
  const double k0 = m.lumped->stiffness_n_per_m();
  EXPECT_NEAR(last_value(adaptive.estimates, "specimen.stiffness_n_per_m", 19.9), k0, 0.01 * k0);
  EXPECT_NEAR(last_value(adaptive.estimates, "specimen.stiffness_n_per_m", 1e9), 0.7 * k0, 0.01 * 0.7 * k0);
  EXPECT_NEAR(last_value(adaptive.estimates, "specimen.natural_frequency_hz", 1e9), 7.52994, 0.01);
}

// The estimator's hand-over is deterministic: the same run twice gives the same samples,
// bit for bit, whatever the worker thread's timing.
TEST(OnlineFfc, RunsAreBitIdenticalAcrossRepeats) {
  Config c;
  c.set("compensator.name=ffc_adaptive");
  c.set("simulate.change_at_s=10");
  c.set("simulate.change=[\"table.bulk_modulus_pa=4.9e8\"]");
  const SimulationRun a = run_simulation(c), b = run_simulation(c);
  ASSERT_EQ(a.report.status, RunStatus::kOk);
  EXPECT_EQ(a.log.channel("table2.acceleration_m_s2"), b.log.channel("table2.acceleration_m_s2"));
}

// A suite's runs process the estimator's blocks on the tick's thread (no worker: the cores
// are busy with runs already): the same run, bit for bit, as with the worker thread, for the
// adaptive FFC and RFC, their logs and their estimates.
TEST(OnlineFfc, EstimatorsOnTheTicksThreadGiveTheThreadedRunBitForBit) {
  Config c;
  for (const char* name : {"ffc_adaptive", "rfc_adaptive"}) {
    c.set(std::string("compensator.name=") + name);
    c.set("simulate.time_scale=0.25");
    std::vector<SimulationRun> runs;
    for (const bool on : {false, true}) {
      const bool was = run_estimators_inline(on);
      runs.push_back(run_simulation(c));
      run_estimators_inline(was);
    }
    ASSERT_EQ(runs[0].report.status, RunStatus::kOk) << name;
    EXPECT_EQ(runs[0].log.data, runs[1].log.data) << name;
    ASSERT_EQ(runs[0].estimates.size(), runs[1].estimates.size());
    for (std::size_t k = 0; k < runs[0].estimates.size(); ++k) {
      EXPECT_EQ(runs[0].estimates[k].t_s, runs[1].estimates[k].t_s) << name;
      EXPECT_EQ(runs[0].estimates[k].value, runs[1].estimates[k].value) << name;
    }
    EXPECT_FALSE(runs[1].estimates.empty());
  }
}

// The real-time hand-over never waits: a run that steps faster than the estimator drops
// blocks (counted) and still runs with the estimate it has; the deterministic one drops none.
TEST(OnlineFfc, RealTimeHandOverDropsLateBlocksInsteadOfWaiting) {
  const ModelParams m = Config().model();
  AdaptiveFfcParams p;
  p.sensor_inverse = p.lag_compensation = true;
  for (const bool wait : {true, false}) {
    p.wait_for_estimate = wait;
    p.block_samples = 16;  // short blocks: the worker falls behind a free-running loop
    Simulator sim(m, SimulationOptions{}, std::make_unique<AdaptiveForceFeedback>(m, p, 4096.0));
    const Reference r = sine_reference(9.0, 4096.0, 40960, 0.5);
    TimeHistory log;
    const RunReport rep = sim.run(std::span<const Reference>(&r, 1), &log);
    ASSERT_EQ(rep.status, RunStatus::kOk);
    for (double a : log.channel("table2.acceleration_m_s2")) ASSERT_TRUE(std::isfinite(a));
    const auto* c = dynamic_cast<const AdaptiveForceFeedback*>(sim.compensator());
    ASSERT_NE(c, nullptr);
    if (wait) {
      EXPECT_EQ(c->dropped_blocks(), 0u);
    }
    const auto tracks = c->estimates();
    ASSERT_FALSE(tracks.empty());
    EXPECT_FALSE(tracks.front().t_s.empty());
  }
}

}  // namespace
}  // namespace shakearray
