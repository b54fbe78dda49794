// Drive iteration (iterate/), the measured transfer matrix, `shakearray iterate`, the
// online adaptive inverse (compensators/aic.hpp), and a drive file played back.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "shakearray/experiments/runs/alloc_counter.hpp"
#include "shakearray/compensators/aic.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/record.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/iterate_report.hpp"
#include "shakearray/experiments/runs/iterate_run.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/iterate/drive_file.hpp"
#include "shakearray/iterate/drive_iteration.hpp"
#include "temp_folder.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;

// Emits a prescribed correction on table 1, for the correction path's check.
class Inject final : public Compensator {
 public:
  explicit Inject(std::vector<double> u) : u_(std::move(u)) {}
  std::string_view name() const noexcept override { return "inject"; }
  void reset() noexcept override { k_ = 0; }
  void step(const LoopSignals&, std::span<double> d) noexcept override {
    d[0] = k_ < u_.size() ? u_[k_] : 0.0;
    ++k_;
  }
  std::vector<std::string> required_signals() const override { return {}; }

 private:
  std::vector<double> u_;
  std::size_t k_ = 0;
};

// Simulator::digital_loop is the time view's path from a drive correction to the measured
// accelerations: its state space, stepped, gives the logged sensor signals of a run whose
// only input is that correction (the linear model, exact to rounding), with and without a
// computational delay.
// A black-box table too (core/lti_table.hpp): a fractional command delay and a compliance
// coupling it to the lumped specimen.
TEST(CorrectionPath, TheStateSpaceIsTheTimeViewsResponse) {
  const std::vector<std::string> transfer{"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.6]]",
                                          "table.delay_s=0.0043", "table.compliance.num=[1.0]",
                                          "table.compliance.den=[6000.0, 2.0e5, 4.0e7]"};
  const std::vector<std::string> undelayed{"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.6]]",
                                           "table.transfer.real_poles_hz=[40.0]"};
  for (int delay : {0, 2, 10, 12, 20}) {
    SimulationOptions o;
    o.sample_rate_hz = 1024.0;
    o.delay_samples = delay % 10;
    const ModelParams m = delay >= 20 ? model_with(undelayed) : delay >= 10 ? model_with(transfer) : model_with();
    const std::size_t n = 2048;
    std::vector<double> u(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) u[k] = 0.01 * std::sin(0.05 * static_cast<double>(k)) * (k < 1500);
    const StateSpace S = Simulator(m, o).digital_loop();
    ASSERT_EQ(S.B.cols(), 2);
    Simulator sim(m, o, std::make_unique<Inject>(u));
    const Reference rest = testing::at_rest(o.sample_rate_hz, n);
    TimeHistory log;
    (void)sim.run(std::span<const Reference>(&rest, 1), &log);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(S.A.rows());
    double worst = 0.0, peak = 0.0;
    const auto a1 = log.channel("table1.measured_acceleration_m_s2"),
               a2 = log.channel("table2.measured_acceleration_m_s2");
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::VectorXd y = S.C * z;
      worst = std::max({worst, std::abs(y(0) - a1[k]), std::abs(y(1) - a2[k])});
      peak = std::max(peak, std::abs(a1[k]));
      Eigen::VectorXd in = Eigen::VectorXd::Zero(2);
      in(0) = u[k];
      z = S.A * z + S.B * in;
    }
    EXPECT_GT(peak, 1e-3) << "delay " << delay;
    EXPECT_LT(worst, 1e-9 * peak) << "delay " << delay;
  }
}

// A small loop for the iteration's own tests: the default dual tables and specimen at
// 1024 Hz, and a 12 s target of band-limited noise (1-15 Hz) through the record pipeline
// (taper, pad, baseline), inside the corrected band 0.5-30 Hz.
struct SmallLoop {
  ModelParams model = model_with({"simulate.sample_rate_hz=1024"});
  SimulationOptions options;
  Reference target;
  iterate::InverseOptions band;
  SmallLoop() {
    options.sample_rate_hz = 1024.0;
    GroundMotion g;
    g.dt_s = 1.0 / options.sample_rate_hz;
    g.acceleration_m_s2 = band_limited_noise(12 * 1024, options.sample_rate_hz, 1.0, 15.0, 5);
    for (double& a : g.acceleration_m_s2) a *= 0.3;
    MotionProcessing p;
    p.amplitude_scale = 1.0;
    target = prepare_reference(g, p, options.sample_rate_hz);
    band.f_lo_hz = 0.5;
    band.f_hi_hz = 30.0;
    band.regularization = 0.0;
  }
  [[nodiscard]] iterate::Drive target_drive() const {
    iterate::Drive d;
    for (int i = 0; i < model.n_tables(); ++i) {
      d.a.push_back(target.acceleration_m_s2);
      d.v.push_back(target.velocity_m_s);
      d.d.push_back(target.displacement_m);
    }
    return d;
  }
  // The model's matrix times `scale` (a known error), on a 0.125 Hz grid to 100 Hz.
  [[nodiscard]] iterate::TransferMatrix matrix(double scale) const {
    std::vector<double> f;
    for (int k = 0; k <= 800; ++k) f.push_back(0.125 * k);
    Simulator sim(model, options);
    return iterate::model_transfer_matrix(f, [&](double hz) -> Eigen::MatrixXcd {
      if (hz <= 0.0) return Eigen::MatrixXcd::Identity(2, 2);
      return scale * sim.digital_frf(hz);
    });
  }
  // One run of a drive: the true table accelerations (noise-free, linear).
  [[nodiscard]] iterate::RunLoop loop() const {
    return [this](int, const iterate::Drive& drive) {
      Simulator sim(model, options);
      const std::vector<Reference> refs = drive_references(drive, options.sample_rate_hz);
      TimeHistory log;
      (void)sim.run(refs, &log);
      iterate::LoopRun r;
      for (int i = 0; i < model.n_tables(); ++i)
        r.measured.push_back(log.channel(channel_name(i, Channel::kAcceleration)));
      return r;
    };
  }
};

// With the exact matrix scaled by 1.2 (a 20 % error) and beta = 0.8, the analytic answer
// per frequency: run 1's error is (1 - 1/1.2) r, a sixth of the target, and every run after
// multiplies it by 1 - beta / 1.2 = 1/3.
TEST(DriveIteration, ConvergesAsTheFrfErrorSaysOnALinearPlant) {
  const SmallLoop s;
  const iterate::RegularizedInverse inv(s.matrix(1.2), s.band);
  iterate::IterationOptions o;
  o.beta = 0.8;
  o.max_iterations = 4;
  o.target_nrms_pct = 0.0;
  const iterate::IterationResult r =
      iterate::iterate_drive(s.target_drive(), inv, s.options.sample_rate_hz, o, s.loop());
  ASSERT_EQ(r.steps.size(), 5u) << r.message;
  EXPECT_EQ(r.stop, iterate::StopReason::kMaxIterations);
  EXPECT_GT(r.steps[0].worst_measured_nrms_pct, 10.0);  // the loop as it is
  EXPECT_NEAR(r.steps[1].worst_measured_nrms_pct, 100.0 / 6.0, 1.0);
  for (int k = 2; k <= 4; ++k) {
    const double ratio = r.steps[static_cast<std::size_t>(k)].worst_measured_nrms_pct /
                         r.steps[static_cast<std::size_t>(k - 1)].worst_measured_nrms_pct;
    EXPECT_NEAR(ratio, 1.0 / 3.0, 0.05) << "run " << k;
  }
  EXPECT_LT(r.steps[4].worst_measured_nrms_pct, 0.8);
  EXPECT_EQ(r.best_iteration, 4);
}

// The matrix underestimated by 20 % (scale 0.8) makes each correction 1.25 times too
// large: beta = 0.5 still converges (factor 0.375), beta = 1.9 grows (factor 1.375), which
// is detected at run 2, and run 1's drive is kept.
TEST(DriveIteration, DetectsDivergenceWhenBetaIsTooLargeAndKeepsTheBest) {
  const SmallLoop s;
  const iterate::RegularizedInverse inv(s.matrix(0.8), s.band);
  iterate::IterationOptions o;
  o.max_iterations = 4;
  o.target_nrms_pct = 0.0;
  o.beta = 0.5;
  const iterate::IterationResult ok =
      iterate::iterate_drive(s.target_drive(), inv, s.options.sample_rate_hz, o, s.loop());
  EXPECT_EQ(ok.stop, iterate::StopReason::kMaxIterations) << ok.message;
  EXPECT_LT(ok.steps.back().worst_measured_nrms_pct, ok.steps[1].worst_measured_nrms_pct / 5.0);
  o.beta = 1.9;
  iterate::Drive kept;
  int runs = 0;
  const iterate::RunLoop loop = s.loop();
  const iterate::IterationResult bad =
      iterate::iterate_drive(s.target_drive(), inv, s.options.sample_rate_hz, o, [&](int k, const iterate::Drive& d) {
        ++runs;
        if (k == 1) kept = d;
        return loop(k, d);
      });
  EXPECT_EQ(bad.stop, iterate::StopReason::kDiverged) << bad.message;
  EXPECT_EQ(runs, 3);
  EXPECT_NEAR(bad.steps[1].worst_measured_nrms_pct, 25.0, 1.5);
  EXPECT_GT(bad.steps[2].worst_measured_nrms_pct, 1.3 * bad.steps[1].worst_measured_nrms_pct);
  EXPECT_EQ(bad.best_iteration, 1);
  EXPECT_EQ(bad.best_drive.a, kept.a);
  EXPECT_NE(bad.message.find("diverged at run 2"), std::string::npos) << bad.message;
}

// On the coupled array (the 12000 kg specimen between the tables) the full matrix
// corrects the interaction the diagonal leaves: with the exact matrix, the full iteration
// is at the band's floor after one run, the per-table one still several times above it
// after three.
TEST(DriveIteration, TheFullMatrixBeatsTheDiagonalOnACoupledArray) {
  const SmallLoop s;
  iterate::IterationOptions o;
  o.max_iterations = 3;
  o.target_nrms_pct = 0.0;
  iterate::InverseOptions band = s.band;
  const iterate::IterationResult full = iterate::iterate_drive(
      s.target_drive(), iterate::RegularizedInverse(s.matrix(1.0), band), s.options.sample_rate_hz, o, s.loop());
  band.diagonal = true;
  const iterate::IterationResult diag = iterate::iterate_drive(
      s.target_drive(), iterate::RegularizedInverse(s.matrix(1.0), band), s.options.sample_rate_hz, o, s.loop());
  ASSERT_EQ(full.steps.size(), 4u);
  ASSERT_EQ(diag.steps.size(), 4u);
  EXPECT_LT(full.steps[1].worst_measured_nrms_pct, 1.0);
  for (int k = 1; k <= 3; ++k)
    EXPECT_GT(diag.steps[static_cast<std::size_t>(k)].worst_measured_nrms_pct,
              3.0 * full.steps[static_cast<std::size_t>(k)].worst_measured_nrms_pct)
        << "run " << k;
}

// The exact matrix's regularized inverse is its inverse (eps = 0), and a bin where the
// tables cannot be told apart is refused naming its frequency; a truncated bin (low
// coherence) is not corrected and not refused.
TEST(RegularizedInverse, InvertsAndRefusesAnIllConditionedBinByName) {
  const SmallLoop s;
  iterate::TransferMatrix m = s.matrix(1.0);
  const iterate::RegularizedInverse inv(m, s.band);
  Simulator sim(s.model, s.options);
  for (double f : {0.5, 3.0, 9.0, 29.875}) {  // on the matrix's bins: exact
    const Eigen::MatrixXcd e = inv.at(f) * sim.digital_frf(f) - Eigen::MatrixXcd::Identity(2, 2);
    EXPECT_LT(e.norm(), 1e-9) << f << " Hz";
  }
  // Between bins, linearly interpolated: close where the matrix is smooth.
  EXPECT_LT((inv.at(3.0625) * sim.digital_frf(3.0625) - Eigen::MatrixXcd::Identity(2, 2)).norm(), 1e-3);
  EXPECT_EQ(inv.at(40.0).norm(), 0.0);
  iterate::TransferMatrix bad = m;
  bad.h[100].row(1) = bad.h[100].row(0);  // 12.5 Hz: both rows alike
  try {
    (void)iterate::RegularizedInverse(bad, s.band);
    ADD_FAILURE() << "a singular bin was accepted";
  } catch (const iterate::IllConditionedError& e) {
    EXPECT_NE(std::string(e.what()).find("at 12.5 Hz"), std::string::npos) << e.what();
  }
  bad.coherence[100](1) = 0.1;  // not trusted: truncated instead
  const iterate::RegularizedInverse truncated(bad, s.band);
  EXPECT_EQ(truncated.conditioning().truncated_bins, 1);
  EXPECT_EQ(truncated.at(12.5).norm(), 0.0);
  iterate::InverseOptions diag = s.band;
  diag.diagonal = true;
  iterate::TransferMatrix zero = m;
  zero.h[40](0, 0) = 0.0;  // 5 Hz
  EXPECT_THROW((void)iterate::RegularizedInverse(zero, diag), iterate::IllConditionedError);
}

// The matrix measured from a noise run with sensor noise, the sensor divided out, is the
// digital loop's frequency view (two views of one model), within the H1 estimate's random
// error: per bin and row, |H^_ij - H_ij| <= 5 eps |H_i,:|, eps = sqrt((1 - g^2) / (2 n g^2))
// the normalized random error of Bendat & Piersol (Random Data, 4th ed., eq. 9.90) for n
// averages at multiple coherence g^2 (n counted as half the overlapping segments), plus 1 %
// for the resolution bias near the specimen mode, over 0.5-40 Hz.
TEST(MeasuredMatrix, AgreesWithTheDigitalFrequencyView) {
  Config c;
  const MeasuredMatrix m = measure_transfer_matrix(c, 0.045);
  Simulator sim(c.model(), c.simulation_options());
  const double n = 0.5 * m.matrix.segments;
  double worst = 0.0, worst_coh = 1.0;
  for (std::size_t k = 0; k < m.matrix.f_hz.size(); ++k) {
    const double f = m.matrix.f_hz[k];
    if (f < 0.5 || f > 40.0) continue;
    const Eigen::MatrixXcd h = sim.digital_frf(f);
    for (int i = 0; i < 2; ++i) {
      const double g2 = m.matrix.coherence[k](i);
      worst_coh = std::min(worst_coh, g2);
      const double eps = std::sqrt((1.0 - g2) / (2.0 * n * g2));
      const double row = h.row(i).cwiseAbs().maxCoeff();
      for (int j = 0; j < 2; ++j)
        worst = std::max(worst, std::abs(m.matrix.h[k](i, j) - h(i, j)) / ((5.0 * eps + 0.01) * row));
    }
  }
  EXPECT_LT(worst, 1.0);
  EXPECT_GT(worst_coh, 0.9);
}

// The drive iteration's goals on the default El Centro run with the 12000 kg specimen, the matrix
// measured from a noise run with sensor noise: J2 < 5 % on every table within 5 runs with
// the full matrix; the diagonal does worse; J2 < 10 % with the matrix measured at a tenth
// of the test's level with the valve-flow nonlinearity on. The best drive, written and
// played back by simulate, gives the same run to the digit.
class IterateGoal : public TempFolderTest {
 protected:
  IterateGoal() : TempFolderTest("iterate") {}
  static double worst_j2(const iterate::IterationStep& s) { return worst_acceleration_nrms_percent(s.metrics); }
};

TEST_F(IterateGoal, TracksTheDefaultRunWithinFivePercentAndPlaysTheDriveBack) {
  Config c;
  c.set("iterate.online=\"\"");
  const IterateRun full = run_drive_iteration(c);
  ASSERT_TRUE(full.ok()) << full.failure << full.result.message;
  ASSERT_LE(full.result.best_iteration, 5);
  const iterate::IterationStep& best = full.result.steps[static_cast<std::size_t>(full.result.best_iteration)];
  EXPECT_LT(worst_j2(best), 5.0);
  EXPECT_GT(worst_j2(full.result.steps[0]), 25.0);  // TVC alone with the specimen
  c.set("iterate.mode=\"diagonal\"");
  c.set("iterate.target_nrms_pct=0");
  const IterateRun diag = run_drive_iteration(c);
  ASSERT_TRUE(diag.ok()) << diag.failure << diag.result.message;
  const iterate::IterationStep& dbest = diag.result.steps[static_cast<std::size_t>(diag.result.best_iteration)];
  EXPECT_GT(worst_j2(dbest), 3.0 * worst_j2(best));
  EXPECT_GT(worst_j2(diag.result.steps[1]), 15.0);  // run 1: the interaction left in

  // Every table's drive starts and ends at rest, and stays consistent (its displacement
  // the integral of its velocity).
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& v = full.result.best_drive.v[i];
    const auto& d = full.result.best_drive.d[i];
    EXPECT_EQ(v.front(), 0.0);
    EXPECT_EQ(d.front(), 0.0);
    EXPECT_LT(std::abs(v.back()), 1e-12);
    EXPECT_LT(std::abs(d.back()), 1e-12);
    const Reference again = integrate_reference(full.result.best_drive.a[i], full.fs_hz);
    EXPECT_LT(std::abs(again.displacement_m[d.size() / 2] - d[d.size() / 2]), 1e-12);
  }

  // The drive file played back.
  const std::filesystem::path drive = dir_ / "drive.csv";
  write_drive_csv(drive, full.result.best_drive, full.fs_hz);
  const std::vector<Reference> back = iterate::load_drive_file(drive, 2, full.fs_hz);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].acceleration_m_s2, full.result.best_drive.a[1]);
  EXPECT_EQ(back[0].displacement_m, full.result.best_drive.d[0]);
  Config play;
  play.set("simulate.drive=\"" + drive.string() + "\"");
  const SimulationRun r = run_simulation(play);
  ASSERT_EQ(r.metrics.tables.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_EQ(r.metrics.tables[i].acceleration.nrms_error_percent,
              best.metrics.tables[i].acceleration.nrms_error_percent);
}

TEST_F(IterateGoal, TracksWithinTenPercentFromATenthLevelMatrixWithTheValveNonlinearity) {
  Config c;
  c.set("iterate.online=\"\"");
  c.set("iterate.identification_level=0.1");
  c.set("simulate.valve_flow_nonlinearity=true");
  const IterateRun run = run_drive_iteration(c);
  ASSERT_TRUE(run.ok()) << run.failure << run.result.message;
  EXPECT_LE(run.result.best_iteration, 5);
  EXPECT_LT(worst_j2(run.result.steps[static_cast<std::size_t>(run.result.best_iteration)]), 10.0);
}

// The online inverse: its step allocates nothing, and one pass of the default run takes
// at least a third off TVC's error with the specimen (29.7 %).
TEST(AdaptiveInverse, StepsWithoutAllocatingAndCutsTheDefaultRunsError) {
  Config c;
  const ModelParams m = c.model();
  AdaptiveInverseControl aic(m, AicParams{}, 4096.0);
  std::vector<double> values(2 * kLoopSignalsPerTable, 0.01), out(2);
  LoopSignals in;
  in.n_tables = 2;
  in.dt_s = 1.0 / 4096.0;
  in.values = values;
  EXPECT_EQ(allocations_during([&] {
              for (int k = 0; k < 5000; ++k) {
                values[loop_signal_index(0, LoopSignal::kReferenceAcceleration)] = std::sin(0.01 * k);
                aic.step(in, out);
              }
            }),
            0);
  EXPECT_TRUE(std::isfinite(out[0]));
  c.set("compensator.name=\"aic\"");
  const SimulationRun r = run_simulation(c);
  ASSERT_EQ(r.report.status, RunStatus::kOk);
  for (const TableMetrics& t : r.metrics.tables) EXPECT_LT(t.acceleration.nrms_error_percent, 20.0);
  AicParams bad;
  bad.tap_spacing_s = 1e-5;
  EXPECT_THROW(AdaptiveInverseControl(m, bad, 4096.0), std::invalid_argument);
}

// The filtered regressors in the loop's modal coordinates (N state vectors) against the N^2
// dense state steps: the same corrections and weights to rounding over 20000 ticks of
// seeded references and measurements, with the cross filters (the taps in registers) and
// without (the taps for any pairs). The loops whose poles are near-defective fail the
// modal form's impulse-response check and run dense: a delay chain's, and three identical
// tables' (their repeated poles).
TEST(AdaptiveInverse, TheModalFormGivesTheDenseFormsCorrections) {
  for (const int N : {2})
    for (const bool cross : {true, false}) {
      Config c;
      c.set("array.tables=" + std::to_string(N));
      const ModelParams m = c.model();
      AicParams p;
      p.cross = cross;
      p.step_size = 0.05;
      AdaptiveInverseControl modal(m, p, 4096.0), dense(m, p, 4096.0);
      ASSERT_TRUE(modal.modal()) << N;
      dense.use_dense_form();
      std::mt19937_64 rng(20261222);
      std::normal_distribution<double> g(0.0, 1.0);
      std::vector<double> values(static_cast<std::size_t>(N * kLoopSignalsPerTable), 0.0);
      std::vector<double> a(static_cast<std::size_t>(N)), b(static_cast<std::size_t>(N));
      const LoopSignals in{N, 0.0, 1.0 / 4096.0, values};
      double largest = 0.0, worst = 0.0;
      for (int k = 0; k < 20000; ++k) {
        for (int i = 0; i < N; ++i) {
          const double t = k / 4096.0;
          values[loop_signal_index(i, LoopSignal::kReferenceAcceleration)] = std::sin(2.0 * std::numbers::pi * (3.0 + i) * t);
          values[loop_signal_index(i, LoopSignal::kReferenceDisplacement)] = 1e-3 * std::cos(2.0 * std::numbers::pi * 3.0 * t);
          values[loop_signal_index(i, LoopSignal::kMeasuredAcceleration)] =
              0.9 * values[loop_signal_index(i, LoopSignal::kReferenceAcceleration)] + 0.01 * g(rng);
        }
        modal.step(in, a);
        dense.step(in, b);
        for (int i = 0; i < N; ++i) {
          largest = std::max(largest, std::abs(b[static_cast<std::size_t>(i)]));
          worst = std::max(worst, std::abs(a[static_cast<std::size_t>(i)] - b[static_cast<std::size_t>(i)]));
        }
      }
      EXPECT_GT(largest, 1e-4) << "the weights adapted";
      EXPECT_LE(worst, 1e-9 * largest) << N << " tables, cross " << cross;
      const std::vector<double> wa = modal.weights(), wb = dense.weights();
      ASSERT_EQ(wa.size(), wb.size());
      double wl = 0.0, wd = 0.0;
      for (std::size_t k = 0; k < wa.size(); ++k) {
        wl = std::max(wl, std::abs(wb[k]));
        wd = std::max(wd, std::abs(wa[k] - wb[k]));
      }
      EXPECT_LE(wd, 1e-9 * wl);
    }
  Config c;
  const ModelParams m = c.model();
  EXPECT_FALSE(AdaptiveInverseControl(m, AicParams{}, 4096.0, 2).modal());
  Config three;
  three.set("array.tables=3");
  EXPECT_FALSE(AdaptiveInverseControl(three.model(), AicParams{}, 4096.0).modal());
  // weights() and set_initial_weights() speak the same layout, w(i, j, l) at (i N + j) taps + l.
  AdaptiveInverseControl w(m, AicParams{}, 4096.0);
  std::vector<double> start(w.weights().size());
  for (std::size_t k = 0; k < start.size(); ++k) start[k] = static_cast<double>(k);
  w.set_initial_weights(start);
  EXPECT_EQ(w.weights(), start);
}

// The drive file refuses, naming the line, what it cannot play back as written.
TEST(DriveFile, RefusesWhatItCannotPlayNamingTheLine) {
  const std::string head = "t_s,table1.drive_acceleration_m_s2,table1.drive_velocity_m_s,table1.drive_displacement_m\n";
  auto error = [](const std::string& text, int n) {
    try {
      (void)iterate::parse_drive(text, "d.csv", n, 4.0);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::vector<Reference> ok = iterate::parse_drive(head + "0,1,2,3\n0.25,4,5,6\n", "d.csv", 1, 4.0);
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].acceleration_m_s2, (std::vector<double>{1.0, 4.0}));
  EXPECT_EQ(ok[0].displacement_m, (std::vector<double>{3.0, 6.0}));
  EXPECT_NE(error(head + "0,1,2,3\n0.3,4,5,6\n", 1).find("d.csv line 3: the time step is not 1 / 4 Hz"),
            std::string::npos);
  EXPECT_NE(error(head + "0,1,2,3\n0.25,inf,5,6\n", 1).find("line 3: a value that is not a finite number"),
            std::string::npos);
  EXPECT_NE(error(head + "0,1,2\n", 1).find("line 2: 3 values, the header has 4"), std::string::npos);
  EXPECT_NE(error(head + "0,1,2,3\n", 1).find("fewer than 2 samples"), std::string::npos);
  EXPECT_NE(error(head + "0,1,2,3\n0.25,4,5,6\n", 2).find("line 1: the header must be"), std::string::npos);
  EXPECT_NE(error("", 1).find("empty file"), std::string::npos);
}

}  // namespace
}  // namespace shakearray
