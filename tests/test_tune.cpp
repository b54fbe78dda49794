// Tuning: the optimizer on problems with analytic optima, the loop measures
// against independent answers, the tuning of TVC and of a compensator, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/core/analytic.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/tvc.hpp"
#include "shakearray/experiments/paper/paper.hpp"
#include "shakearray/experiments/runs/tune_run.hpp"
#include "shakearray/tune/loop_measures.hpp"
#include "shakearray/tune/optimizer.hpp"

namespace shakearray {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// min (x - 1)^2 + (y - 2)^2 subject to x + y <= 2: the optimum is the projection of (1, 2)
// on the line, (0.5, 1.5), with objective 0.5.
tune::Evaluation projection_problem(std::span<const double> x) {
  tune::Evaluation e;
  e.objective = (x[0] - 1.0) * (x[0] - 1.0) + (x[1] - 2.0) * (x[1] - 2.0);
  e.constraints.push_back({"sum", x[0] + x[1], 2.0, true});
  return e;
}

const std::vector<tune::Variable> kBox{{"x", 0.0, -3.0, 3.0, false}, {"y", 0.0, -3.0, 3.0, false}};

TEST(Optimizer, ConstrainedAlgorithmsReachTheAnalyticOptimum) {
  for (const char* algorithm : {"LN_COBYLA", "AUGLAG"}) {
    tune::OptimizerOptions o;
    o.algorithm = algorithm;
    o.max_evaluations = 3000;
    o.rel_tol = 1e-8;
    const tune::OptimizerResult r = tune::minimize(kBox, projection_problem, o);
    EXPECT_TRUE(r.constrained) << algorithm;
    ASSERT_TRUE(r.feasible()) << algorithm;
    EXPECT_NEAR(r.x[0], 0.5, 2e-3) << algorithm;
    EXPECT_NEAR(r.x[1], 1.5, 2e-3) << algorithm;
    EXPECT_NEAR(r.optimum.objective, 0.5, 2e-3) << algorithm;
    EXPECT_EQ(r.evaluations, static_cast<int>(r.trajectory.size()));
    EXPECT_LE(r.evaluations, o.max_evaluations);
  }
}

TEST(Optimizer, AlgorithmsWithoutConstraintsGetThePenaltyAndStayFeasible) {
  for (const char* algorithm : {"LN_BOBYQA", "LN_SBPLX", "GN_DIRECT_L"}) {
    tune::OptimizerOptions o;
    o.algorithm = algorithm;
    o.max_evaluations = 3000;
    o.rel_tol = 1e-8;
    const tune::OptimizerResult r = tune::minimize(kBox, projection_problem, o);
    EXPECT_FALSE(r.constrained) << algorithm;
    // The penalty is exact (linear in the violation, its weight above the multiplier 1):
    // the best feasible point is the optimum.
    ASSERT_TRUE(r.feasible()) << algorithm;
    EXPECT_NEAR(r.x[0] + r.x[1], 2.0, 1e-2) << algorithm;
    EXPECT_NEAR(r.optimum.objective, 0.5, 1e-2) << algorithm;
  }
}

TEST(Optimizer, TheBudgetAndTheLogScaleAreKept) {
  tune::OptimizerOptions o;
  o.max_evaluations = 7;
  const tune::OptimizerResult r = tune::minimize(kBox, projection_problem, o);
  EXPECT_EQ(r.evaluations, 7);
  EXPECT_EQ(r.stopped, "MAXEVAL_REACHED");
  // A log-scaled variable: the minimum of (log10 x - 1)^2 on [0.1, 1000] is at x = 10.
  tune::OptimizerOptions l;
  l.algorithm = "LN_BOBYQA";
  l.rel_tol = 1e-10;
  const tune::OptimizerResult g = tune::minimize(
      {{"gain", 1.0, 0.1, 1000.0, true}},
      [](std::span<const double> x) {
        tune::Evaluation e;
        e.objective = std::pow(std::log10(x[0]) - 1.0, 2);
        return e;
      },
      l);
  EXPECT_NEAR(g.x[0], 10.0, 1e-3);
}

TEST(Optimizer, TheTimeBudgetStopsTheSearch) {
  tune::OptimizerOptions o;
  o.max_evaluations = 100000;
  o.max_time_s = 0.05;
  o.rel_tol = 1e-15;
  const auto t0 = std::chrono::steady_clock::now();
  const tune::OptimizerResult r = tune::minimize(
      kBox,
      [](std::span<const double> x) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        return projection_problem(x);
      },
      o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.stopped, "MAXTIME_REACHED");
  EXPECT_LT(s, 1.0);
  EXPECT_LT(r.evaluations, 100);
}

TEST(Optimizer, AFixedSeedReproducesTheRunExactly) {
  tune::OptimizerOptions o;
  o.algorithm = "GN_ISRES";
  o.random_start = true;
  o.seed = 7;
  o.max_evaluations = 300;
  const tune::OptimizerResult a = tune::minimize(kBox, projection_problem, o);
  const tune::OptimizerResult b = tune::minimize(kBox, projection_problem, o);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t k = 0; k < a.trajectory.size(); ++k) EXPECT_EQ(a.trajectory[k].objective, b.trajectory[k].objective);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.x_initial, b.x_initial);
  o.seed = 8;
  const tune::OptimizerResult c = tune::minimize(kBox, projection_problem, o);
  EXPECT_NE(a.x_initial, c.x_initial);
  // The start is inside the box.
  for (double x : a.x_initial) EXPECT_TRUE(x >= -3.0 && x <= 3.0);
}

TEST(Optimizer, AFailedCandidateIsInfeasibleNotAnException) {
  tune::OptimizerOptions o;
  o.max_evaluations = 200;
  // Points with x > 0 "cannot be run"; the optimum of (x - 1)^2 is then at the boundary.
  const tune::OptimizerResult r = tune::minimize(
      {{"x", -2.0, -3.0, 3.0, false}},
      [](std::span<const double> x) {
        tune::Evaluation e;
        if (x[0] > 0.0)
          e.failure = "cannot run";
        else
          e.objective = (x[0] - 1.0) * (x[0] - 1.0);
        return e;
      },
      o);
  ASSERT_TRUE(r.feasible());
  EXPECT_LE(r.x[0], 0.0);
  EXPECT_NEAR(r.x[0], 0.0, 0.05);
}

TEST(Optimizer, BadOptionsAreRefusedNamingTheField) {
  tune::OptimizerOptions o;
  o.algorithm = "LN_COBYLLA";
  std::string msg = error_of([&] { o.validate("tune"); });
  EXPECT_NE(msg.find("tune.algorithm = \"LN_COBYLLA\" is not an NLopt algorithm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean 'LN_COBYLA'?"), std::string::npos) << msg;
  o.algorithm = "LN_COBYLA";
  o.max_evaluations = 0;
  msg = error_of([&] { o.validate("tune"); });
  EXPECT_NE(msg.find("tune.max_evaluations = 0 must be >= 1"), std::string::npos) << msg;
  o.max_evaluations = 10;
  msg = error_of([&] { (void)tune::minimize({{"x", 5.0, 0.0, 1.0, false}}, projection_problem, o); });
  EXPECT_NE(msg.find("outside its bounds"), std::string::npos) << msg;
}

// The loop measures against independent answers.

TEST(LoopMeasures, TheModalBandResponseEqualsTheExactEvaluator) {
  const ModelParams model = Config().model();
  const ClosedLoop loop = build_closed_loop(model);
  const tune::Band band{0.4, 50.0, 50};
  const tune::BandResponse r = tune::band_response(loop.feedback_loop, 2, band);
  EXPECT_TRUE(r.modal);
  for (std::size_t k = 0; k < r.f_hz.size(); ++k) {
    const Eigen::MatrixXcd exact = loop.acceleration_frf(r.f_hz[k]);
    EXPECT_LT((exact - r.h[k]).cwiseAbs().maxCoeff(), 1e-8 * exact.cwiseAbs().maxCoeff()) << r.f_hz[k];
  }
  // Its poles are the loop's.
  const tune::Damping a = tune::least_damping(r.poles), b = tune::least_damping(loop.loop_poles);
  EXPECT_NEAR(a.least_ratio, b.least_ratio, 1e-9);
}

TEST(LoopMeasures, LeastDampingIsThatOfTheWorstPole) {
  Eigen::VectorXcd p(3);
  const double w = 10.0;
  p << std::complex<double>(-0.05 * w, w * std::sqrt(1 - 0.0025)), std::complex<double>(-3.0, 0.0),
      std::complex<double>(0.2, 5.0);
  EXPECT_NEAR(tune::least_damping(p.head(2)).least_ratio, 0.05, 1e-12);
  EXPECT_NEAR(tune::least_damping(p).least_ratio, -0.2 / std::abs(p(2)), 1e-12);  // unstable: negative
}

// A stable LTI compensator whose Tustin realization has its pole at z = 0 (a continuous
// pole at s = -2 fs), on the reference (feedforward: outside the loop, so its pole is the
// loop's too): that pole, a pure delay, is damped beyond any mode, so the least damping is
// the other poles' (it was NaN).
TEST(LoopMeasures, ADigitalPoleAtZeroIsDampedBeyondAnyMode) {
  class AtZero final : public LtiCompensator {
   public:
    explicit AtZero(double fs) : LtiCompensator(realization_at(fs), fs) {}
    std::string_view name() const noexcept override { return "at_zero"; }
    static StateSpace realization_at(double fs) {
      StateSpace s;
      s.A = Eigen::MatrixXd::Constant(1, 1, -2.0 * fs);
      s.B = Eigen::MatrixXd::Constant(1, 1, 1.0);
      s.C = Eigen::MatrixXd::Constant(1, 1, 1e-4);
      s.D = Eigen::MatrixXd::Zero(1, 1);
      s.states = {{"x", ""}};
      s.inputs = {{"table1.reference_acceleration", ""}};
      s.outputs = {{"table1.drive_correction", ""}};
      return s;
    }
  };
  const ModelParams m = Config{}.model();
  SimulationOptions o;
  const Simulator sim(m, o, std::make_unique<AtZero>(o.sample_rate_hz));
  const Eigen::VectorXcd z = sim.digital_loop_poles();
  Eigen::VectorXcd s(z.size());
  std::vector<std::complex<double>> others;
  int at_zero = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    s(i) = std::log(z(i)) * o.sample_rate_hz;  // as the suite maps them
    if (z(i) == 0.0)
      ++at_zero;
    else
      others.push_back(s(i));
  }
  ASSERT_GE(at_zero, 1);
  const double least = tune::least_damping(s).least_ratio;
  EXPECT_TRUE(std::isfinite(least));
  EXPECT_EQ(least, tune::least_damping(Eigen::Map<Eigen::VectorXcd>(others.data(), static_cast<Eigen::Index>(others.size()))).least_ratio);
}

TEST(LoopMeasures, TheStabilityConstraintKeepsFallingPastAnUnstableRealPole) {
  Eigen::VectorXcd p(2);
  p << std::complex<double>(-1.0, 10.0), std::complex<double>(0.5, 0.0);
  const tune::Damping a = tune::least_damping(p);
  EXPECT_EQ(a.least_ratio, -1.0);
  EXPECT_NEAR(a.constraint_value(), -1.0 - std::log1p(0.5 / (2.0 * std::numbers::pi)), 1e-15);
  p(1) = 5.0;
  EXPECT_LT(tune::least_damping(p).constraint_value(), a.constraint_value());
  p(1) = -5.0;  // stable: the damping ratio itself
  EXPECT_NEAR(tune::least_damping(p).constraint_value(), 1.0 / std::sqrt(101.0), 1e-15);
}

TEST(Tune, ACancelBeforeAnEvaluationEndsTheTuningThere) {
  Config c;
  c.set("tune.parameters=[\"tvc.kd_fb_per_m\"]");
  c.set("tune.lower=[1.0]");
  c.set("tune.upper=[30.0]");
  c.set("tune.validation_records=[]");
  c.set("tune.validation_specimens=[]");
  int asked = 0;
  EXPECT_THROW((void)run_tune(c, [&] { return ++asked == 3; }), TuneCancelled);
  EXPECT_EQ(asked, 3);  // asked before each evaluation, and the third stopped it
  asked = 0;
  const TuneRun full = run_tune(c, [&] { return ++asked < 0; });
  EXPECT_EQ(asked, full.result.evaluations);
  EXPECT_GT(asked, 3);
}

TEST(Tune, ASearchStartedUnstableFindsTheStableDesigns) {
  // A negative displacement feedback leaves an unstable real pole; the bounds reach the
  // stable (positive) side.
  Config c;
  c.set("tune.parameters=[\"tvc.kd_fb_per_m\"]");
  c.set("tune.lower=[-10.0]");
  c.set("tune.upper=[30.0]");
  c.set("tune.initial=[-5.0]");
  const TuneProblem p(c);
  const tune::Evaluation start = p.evaluate(c, std::vector<double>{-5.0}, false);
  ASSERT_FALSE(start.feasible());
  EXPECT_LT(start.constraints[0].value, -1.0);
  const tune::OptimizerResult r = tune::minimize(
      p.variables(), [&](std::span<const double> x) { return p.evaluate(c, x, false); },
      optimizer_options(p.section()));
  EXPECT_TRUE(r.feasible()) << r.optimum.constraints[0].value;
  EXPECT_GT(r.x[0], 0.0);
}

TEST(LoopMeasures, MarginsOfAThirdOrderLoopAreTheTextbookOnes) {
  // T(s) = K / (s (s + 1) (s + 2)): the phase crosses -180 deg at w = sqrt 2, where
  // |T| = K / 6, so the gain margin is 20 log10(6 / K). valve_margins takes the return
  // ratio L = -T of a one-table loop (u = d + L u).
  const double K = 1.5;
  const StateSpace L =
      series(series(first_order(0.0, -K, 0.0), first_order(0.0, 1.0, 1.0)), first_order(0.0, 1.0, 2.0));
  const tune::Margins m = tune::valve_margins(L, 0.001, 100.0, 300);
  EXPECT_NEAR(m.gain_margin_db, 20.0 * std::log10(6.0 / K), 1e-6);
  EXPECT_NEAR(m.gain_margin_f_hz, std::sqrt(2.0) / (2.0 * std::numbers::pi), 1e-6);
  // The gain crossover |T(jw)| = 1 solved independently by bisection on w.
  double lo = 0.01, hi = 10.0;
  auto mag = [&](double w) { return K / (w * std::sqrt(w * w + 1.0) * std::sqrt(w * w + 4.0)); };
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mag(mid) > 1.0 ? lo : hi) = mid;
  }
  const double wc = 0.5 * (lo + hi);
  const double phase = -90.0 - (std::atan(wc) + std::atan(wc / 2.0)) * 180.0 / std::numbers::pi;
  EXPECT_NEAR(m.phase_margin_deg, 180.0 + phase, 1e-4);
  EXPECT_NEAR(m.phase_margin_f_hz, wc / (2.0 * std::numbers::pi), 1e-6);
}

// Tuning the loop.

// The default [tune] with the six gains in place of the design targets, each 50 % off the
// designed default (below it), bounds from a fifth to twice the design.
Config six_gains_poor_start() {
  Config c;
  const TvcGains g = c.model().tvc;
  const double d[] = {g.ka_ref_s2_per_m, g.kv_ref_s_per_m, g.kd_ref_per_m,
                      g.ka_fb_s2_per_m,  g.kv_fb_s_per_m,  g.kd_fb_per_m};
  std::string lo = "tune.lower=[", hi = "tune.upper=[", start = "tune.initial=[";
  for (int i = 0; i < 6; ++i) {
    const double a = 0.2 * d[i], b = 2.0 * d[i];
    lo += (i ? ", " : "") + toml_float(std::min(a, b));
    hi += (i ? ", " : "") + toml_float(std::max(a, b));
    start += (i ? ", " : "") + toml_float(0.5 * d[i]);
  }
  c.set(
      "tune.parameters=[\"tvc.ka_ref_s2_per_m\", \"tvc.kv_ref_s_per_m\", \"tvc.kd_ref_per_m\", "
      "\"tvc.ka_fb_s2_per_m\", \"tvc.kv_fb_s_per_m\", \"tvc.kd_fb_per_m\"]");
  c.set(lo + "]");
  c.set(hi + "]");
  c.set(start + "]");
  c.set("tune.max_evaluations=3000");
  return c;
}

TEST(Tune, FlatFromAPoorStartReachesTheDesignedFlatnessWithEveryConstraintHeld) {
  const Config c = six_gains_poor_start();
  const TuneProblem p(c);
  TuneMeasures designed;
  const TvcGains g = c.model().tvc;
  const std::vector<double> x_design{g.ka_ref_s2_per_m, g.kv_ref_s_per_m, g.kd_ref_per_m,
                                     g.ka_fb_s2_per_m,  g.kv_fb_s_per_m,  g.kd_fb_per_m};
  ASSERT_TRUE(p.evaluate(c, x_design, false, &designed).feasible());
  const tune::OptimizerResult r = tune::minimize(
      p.variables(), [&](std::span<const double> x) { return p.evaluate(c, x, false); },
      optimizer_options(p.section()));
  TuneMeasures start, tuned;
  (void)p.evaluate(c, r.x_initial, false, &start);
  const tune::Evaluation e = p.evaluate(c, r.x, false, &tuned);
  ASSERT_TRUE(e.feasible()) << e.failure;
  for (const tune::ConstraintValue& k : e.constraints) EXPECT_TRUE(k.satisfied()) << k.name << " = " << k.value;
  EXPECT_GT(start.flat.worst_db, designed.flat.worst_db + 1.0);  // the start is poor
  EXPECT_LE(tuned.flat.worst_db, designed.flat.worst_db + 1.0)
      << "designed " << designed.flat.worst_db << " dB, start " << start.flat.worst_db << " dB";
}

TEST(Tune, ATunedDobCutoffLowersJ2BelowTheDefaultDobs) {
  Config c;
  c.set("compensator.name=\"dob\"");
  c.set("tune.parameters=[\"compensator.cutoff_hz\"]");
  c.set("tune.lower=[1.0]");
  c.set("tune.upper=[100.0]");
  c.set("tune.objectives=[\"tracking\"]");
  c.set("tune.weights=[1.0]");
  const TuneProblem p(c);
  EXPECT_TRUE(p.variables()[0].log_scale);
  EXPECT_EQ(p.variables()[0].initial, 5.0);  // the DOB's default, from its parameter table
  const tune::OptimizerResult r = tune::minimize(
      p.variables(), [&](std::span<const double> x) { return p.evaluate(c, x, true); }, optimizer_options(p.section()));
  ASSERT_TRUE(r.feasible()) << r.optimum.failure;
  TuneMeasures def, tuned;
  (void)p.evaluate(c, std::vector<double>{5.0}, true, &def);
  (void)p.evaluate(c, r.x, true, &tuned);
  EXPECT_LT(tuned.mean_j2_pct(), def.mean_j2_pct()) << "cutoff " << r.x[0] << " Hz";
  EXPECT_NE(r.x[0], 5.0);
}

TEST(LoopMeasures, SpecimenFeaturesAreThoseOfThePaperCurvesAndTheAnalyticMatrix) {
  // The tune layer's features against the paper's (ClosedLoop, its own grid and refinement)
  // and |H(f_p)| against paper eq. (11).
  const Config c;
  const ModelParams model = c.model();
  const ClosedLoop loop = build_closed_loop(model);
  const tune::Band band{0.4, 50.0, 200};
  const tune::LoopResponse r(loop.feedback_loop, 2, tune::band_checks(band));
  const double fp = model.lumped->natural_frequency_hz;
  const tune::SpecimenFeatures f = tune::specimen_features(r, fp, 0.4, 50.0);
  const paper::SweepCurve p = paper::compute_curve(c, log_frequencies(0.1, 100.0, 1500), 0.0);
  ASSERT_TRUE(f.h11_peak.found() && f.h11_notch.found() && f.h12_peak.found());
  EXPECT_NEAR(f.h11_peak.db, p.features.h11_peak.db, 1e-6);
  EXPECT_NEAR(f.h11_peak.f_hz, p.features.h11_peak.f_hz, 1e-4);
  EXPECT_NEAR(f.h11_notch.db, p.features.h11_notch.db, 1e-6);
  EXPECT_NEAR(f.h12_peak.db, p.features.h12_peak.db, 1e-6);
  EXPECT_NEAR(f.h12_peak.f_hz, p.features.h12_peak.f_hz, 1e-4);
  // Where |H11| has a local peak and notch, they are its largest and smallest values too.
  EXPECT_NEAR(f.h11_max.db, f.h11_peak.db, 1e-9);
  EXPECT_NEAR(f.h11_min.db, f.h11_notch.db, 1e-9);
  const analytic::DualTableResponse a =
      analytic::paper_eq11(model.tables[0], *model.lumped, model.tvc, {0.0, 2.0 * std::numbers::pi * fp});
  EXPECT_NEAR(f.h11_at_fp_db, 20.0 * std::log10(std::abs(a.h11)), 1e-6);
  EXPECT_NEAR(f.h12_at_fp_db, 20.0 * std::log10(std::abs(a.h12)), 1e-6);
}

// The default configuration tuning tvc.kd_fb_per_m in [4, 32] /m by the match objective
// alone, on these features and targets.
Config kd_match(const std::string& features, const std::string& targets) {
  Config c;
  c.set("tune.parameters=[\"tvc.kd_fb_per_m\"]");
  c.set("tune.lower=[4.0]");
  c.set("tune.upper=[32.0]");
  c.set("tune.objectives=[\"match\"]");
  c.set("tune.weights=[1.0]");
  c.set("tune.match_features=" + features);
  c.set("tune.match_targets=" + targets);
  return c;
}

TEST(Tune, TheMatchObjectiveIsTheRmsDistanceToItsTargets) {
  Config c = kd_match("[\"h12_peak_db\", \"h11_distortion_db\", \"h12_at_fp_db\"]", "[0.0, 0.0, 0.0]");
  const TuneProblem p(c);
  EXPECT_EQ(p.match_frequency_hz(), 9.0);
  const double kd = c.model().tvc.kd_fb_per_m;
  TuneMeasures m;
  (void)p.evaluate(c, std::vector<double>{kd}, false, &m);
  ASSERT_TRUE(m.has_features);
  ASSERT_EQ(m.match_values.size(), 3u);
  const double peak = m.features.h12_peak.db, distortion = m.features.h11_peak.db - m.features.h11_notch.db;
  EXPECT_EQ(m.match_values[0], peak);
  EXPECT_EQ(m.match_values[1], distortion);
  EXPECT_EQ(m.match_values[2], m.features.h12_at_fp_db);
  // Targets off by 1, -2 and 0 dB give an RMS of sqrt(5/3).
  c.set("tune.match_targets=[" + toml_float(peak - 1.0) + ", " + toml_float(distortion + 2.0) + ", " +
        toml_float(m.features.h12_at_fp_db) + "]");
  const TuneProblem q(c);
  const tune::Evaluation e = q.evaluate(c, std::vector<double>{kd}, false, &m);
  EXPECT_NEAR(e.objective, std::sqrt(5.0 / 3.0), 1e-9);
}

TEST(Tune, AMatchedPeakIsTheGainABisectionOnThePaperCurveFinds) {
  // H12's peak rises with the displacement feedback (-5.6 dB at 4 /m to +6 dB at 32 /m): the
  // gain whose peak is -1 dB, by the match objective, against bisection on compute_curve.
  Config c = kd_match("[\"h12_peak_db\"]", "[-1.0]");
  c.set("tune.min_damping_ratio=0.0");
  c.set("tune.min_gain_margin_db=0.0");
  c.set("tune.min_phase_margin_deg=0.0");
  c.set("tune.rel_tol=1e-8");
  const TuneProblem p(c);
  const tune::OptimizerResult r = tune::minimize(
      p.variables(), [&](std::span<const double> x) { return p.evaluate(c, x, false); },
      optimizer_options(p.section()));
  ASSERT_TRUE(r.feasible());
  const std::vector<double> f = log_frequencies(0.1, 100.0, 1500);
  auto peak = [&](double kd) {
    Config k = c;
    k.set("tvc.kd_fb_per_m=" + toml_float(kd));
    return paper::compute_curve(k, f, 0.0).features.h12_peak.db;
  };
  double lo = 4.0, hi = 32.0;
  for (int i = 0; i < 50; ++i) (peak(0.5 * (lo + hi)) < -1.0 ? lo : hi) = 0.5 * (lo + hi);
  EXPECT_NEAR(r.x[0], 0.5 * (lo + hi), 1e-3 * hi);
  EXPECT_LT(r.optimum.objective, 0.01);
}

TEST(Tune, TheBareDeviationConstraintBindsTheFlatnessItNames) {
  Config c;
  c.set("tune.max_bare_deviation_db=1.0");
  const TuneProblem p(c);
  TuneMeasures m;
  const tune::Evaluation e = p.evaluate(c, std::vector<double>{2.0, 40.0, 0.9}, false, &m);
  const auto it = std::find_if(e.constraints.begin(), e.constraints.end(),
                               [](const tune::ConstraintValue& v) { return v.name == "bare_deviation_db"; });
  ASSERT_NE(it, e.constraints.end());
  EXPECT_EQ(it->value, m.flat.worst_db);
  EXPECT_TRUE(it->upper);
  EXPECT_FALSE(it->satisfied());  // the designed table deviates by 2.3 dB
}

TEST(Tune, BadSectionsAreRefusedWithAClearMessage) {
  auto msg = [](const std::vector<std::string>& sets) {
    Config c;
    for (const std::string& s : sets) c.set(s);
    return error_of([&] { const TuneProblem p(c); });
  };
  std::string m = msg({"compensator.name=\"dob\"", "tune.parameters=[\"compensator.cutof_hz\"]", "tune.lower=[1.0]",
                       "tune.upper=[10.0]"});
  EXPECT_NE(m.find("unknown parameter 'compensator.cutof_hz', did you mean 'compensator.cutoff_hz'?"),
            std::string::npos)
      << m;
  m = msg({"tune.parameters=[\"tvc.kd_fb_perm\"]", "tune.lower=[1.0]", "tune.upper=[10.0]"});
  EXPECT_NE(m.find("did you mean 'tvc.kd_fb_per_m'?"), std::string::npos) << m;
  m = msg({"compensator.name=\"ffc\"", "tune.parameters=[\"compensator.inverse\"]", "tune.lower=[0.0]",
           "tune.upper=[1.0]"});
  EXPECT_NE(m.find("compensator.inverse is not a number parameter of compensator 'ffc'"), std::string::npos) << m;
  m = msg({"tune.max_evaluations=0"});
  EXPECT_NE(m.find("tune.max_evaluations = 0 must be in [1, 10000000]"), std::string::npos) << m;
  m = msg({"tune.algorithm=\"GN_MAGIC\""});
  EXPECT_NE(m.find("tune.algorithm = \"GN_MAGIC\" is not an NLopt algorithm"), std::string::npos) << m;
  EXPECT_NE(m.find("GN_DIRECT_L"), std::string::npos) << m;  // the known ones listed
  m = msg({"tune.lower=[0.5, 10.0]"});
  EXPECT_NE(m.find("tune.lower has 2 entries but tune.parameters has 3"), std::string::npos) << m;
  m = msg({"compensator.name=\"dob\"", "tune.parameters=[\"compensator.cutoff_hz\"]", "tune.lower=[-1.0]",
           "tune.upper=[10.0]"});
  EXPECT_NE(m.find("must lie within the parameter's limits"), std::string::npos) << m;
  m = msg({"compensator.name=\"notch\"", "tune.parameters=[\"compensator.gain_s2_per_m\"]", "tune.lower=[0.001]",
           "tune.upper=[0.1]"});
  EXPECT_NE(m.find("compensator 'notch' is adaptive"), std::string::npos) << m;
  m = msg({"tune.parameters=[\"tvc.kd_fb_per_m\", \"tvc_design.pair_frequency_hz\"]", "tune.lower=[1.0, 10.0]",
           "tune.upper=[20.0, 80.0]"});
  EXPECT_NE(m.find("mixes tvc gains and tvc_design targets"), std::string::npos) << m;
  m = msg({"tune.objectives=[\"match\"]", "tune.weights=[1.0]"});
  EXPECT_NE(m.find("tune.objectives has match but tune.match_features is empty"), std::string::npos) << m;
  m = msg({"tune.match_features=[\"h12_peak\"]", "tune.match_targets=[7.0]"});
  EXPECT_NE(m.find("unknown feature 'h12_peak', did you mean 'h12_peak_db'?"), std::string::npos) << m;
  m = msg({"tune.match_features=[\"h12_peak_db\"]", "tune.match_targets=[]"});
  EXPECT_NE(m.find("tune.match_targets has 0 entries but tune.match_features has 1"), std::string::npos) << m;
  m = msg({"tune.match_features=[\"h12_peak_db\"]", "tune.match_targets=[7.0]", "specimen.model=\"none\""});
  EXPECT_NE(m.find("features of the loop with a specimen"), std::string::npos) << m;
  m = msg({"tune.match_features=[\"h12_peak_db\"]", "tune.match_targets=[7.0]", "tune.match_frequency_hz=-1.0"});
  EXPECT_NE(m.find("tune.match_frequency_hz = -1 must be >= 0"), std::string::npos) << m;
  m = msg({"tune.validation_specimens=[\"simulate.seed=3\"]"});
  EXPECT_NE(m.find("sets a key outside [specimen]"), std::string::npos) << m;
}

TEST(Tune, BoundsThatExcludeEveryStableDesignAreReportedNamingTheConstraint) {
  // A negative displacement feedback pushes the table away from zero: never stable.
  Config c;
  c.set("tune.parameters=[\"tvc.kd_fb_per_m\"]");
  c.set("tune.lower=[-20.0]");
  c.set("tune.upper=[-1.0]");
  c.set("tune.initial=[-5.0]");
  c.set("tune.max_evaluations=40");
  c.set("tune.validation_records=[]");
  c.set("tune.validation_specimens=[]");
  const TuneRun run = run_tune(c);
  EXPECT_FALSE(run.ok());
  EXPECT_GT(run.result.evaluations, 1);
  EXPECT_LE(run.result.evaluations, 40);
  bool named = false;
  for (const tune::ConstraintValue& k : run.result.optimum.constraints)
    named = named || (k.name == "least_damping_ratio" && !k.satisfied());
  EXPECT_TRUE(named);
}

TEST(Tune, TheRunValidatesOnHeldOutCasesAndItsFragmentReadsBack) {
  Config c;  // the default: flat, the design targets
  const TuneRun run = run_tune(c);
  ASSERT_TRUE(run.ok());
  EXPECT_LE(run.tuned.objective, run.initial.objective);
  ASSERT_EQ(run.validation.size(), 5u);  // training, two records, two specimens
  EXPECT_EQ(run.validation[0].kind, "training");
  EXPECT_EQ(run.validation[1].kind, "record");
  EXPECT_EQ(run.validation[3].kind, "specimen");
  for (const TuneValidationCase& v : run.validation) {
    EXPECT_TRUE(v.failure.empty()) << v.name << ": " << v.failure;
    EXPECT_TRUE(std::isfinite(v.j2_initial_pct) && std::isfinite(v.j2_tuned_pct)) << v.name;
  }
  // A held-out record gives other J2 than the training record (it is another record).
  EXPECT_NE(run.validation[1].j2_initial_pct, run.validation[0].j2_initial_pct);
  // tuned.toml sets the six gains that the tuned design has.
  Config back;
  back.merge_text(run.tuned_toml, "tuned.toml");
  const TvcGains a = back.model().tvc, b = run.tuned_config.model().tvc;
  EXPECT_EQ(a.kd_fb_per_m, b.kd_fb_per_m);
  EXPECT_EQ(a.ka_ref_s2_per_m, b.ka_ref_s2_per_m);
  const TvcDesignTargets t{run.result.x[0], run.result.x[1], run.result.x[2]};
  EXPECT_EQ(design_tvc(c.model().tables.front(), t).kv_fb_s_per_m, a.kv_fb_s_per_m);
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

TEST(TunedTvcSection, TheDesignedRowIsTheAnalyticLoopAndTheTunedOneIsWhatTheSearchFound) {
  const Config c;
  const paper::TunedTvcSection t = paper::compute_tuned_tvc_section(c);
  ASSERT_TRUE(t.failure.empty()) << t.failure;
  ASSERT_TRUE(t.feasible);
  // H12 at f_p under TVC, at the grid point nearest f_p, against the analytic matrix (eq. 10-11).
  const std::vector<double> f = log_frequencies(0.1, 100.0, 2000);
  const double fp = c.model().lumped->natural_frequency_hz;
  double nearest = f[0];
  for (double x : f)
    if (std::abs(x - fp) < std::abs(nearest - fp)) nearest = x;
  const auto H = analytic::lumped_transfer_matrix(c.model(), {0.0, 2.0 * std::numbers::pi * nearest});
  EXPECT_NEAR(t.designed.h12_tvc_at_fp_db, 20.0 * std::log10(std::abs(H(1, 0))), 1e-6);
  // The tuned row holds the gains design_tvc gives for the tuned targets.
  const TvcDesignTargets targets{t.x[0], t.x[1], t.x[2]};
  EXPECT_EQ(t.tuned.gains.kd_fb_per_m, design_tvc(c.model().tables.front(), targets).kd_fb_per_m);
  // What the search asked for: a flatter bare table.
  EXPECT_LT(t.tuned.bare_worst_db, t.designed.bare_worst_db);
}

}  // namespace
}  // namespace shakearray
