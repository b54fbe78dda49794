// The command port and compensator chains (core/compensator.hpp, compensators/framework/
// chain.hpp): against answers that do not use them (a reference scaled by hand), between
// the chain's stepping and its composed realization, and the chain of example 02's lead and
// FFC in both views.
#include <gtest/gtest.h>

#include <random>

#include "shakearray/compensators/framework/chain.hpp"
#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/adaptive_inverse.hpp"
#include "shakearray/compensators/ats.hpp"
#include "shakearray/compensators/mcs.hpp"
#include "shakearray/compensators/polynomial_extrapolation.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/runs/conformance.hpp"
#include "shakearray/experiments/runs/plugins.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

constexpr double kEps = 0.07;

// command_{a,v,d} = eps reference_{a,v,d} on every table: the reference scaled by 1 + eps.
StateSpace scale_realization(int N, double eps) {
  StateSpace s;
  s.A.resize(0, 0);
  s.B.resize(0, 3 * N);
  s.C.resize(3 * N, 0);
  s.D = eps * Eigen::MatrixXd::Identity(3 * N, 3 * N);
  for (int i = 0; i < N; ++i) {
    const std::string tn = "table" + std::to_string(i + 1) + ".";
    for (const char* r : {"reference_acceleration", "reference_velocity", "reference_displacement"})
      s.inputs.push_back({tn + r, ""});
    for (auto c : kCommandNames) s.outputs.push_back({tn + std::string(c), ""});
  }
  return s;
}

class ScaleCommand final : public LtiCompensator {
 public:
  ScaleCommand(int N, double eps, double fs) : LtiCompensator(scale_realization(N, eps), fs) {}
  std::string_view name() const noexcept override { return "scale_command"; }
};

// The same by hand, not LTI-declared; `declare` false: it writes commands without saying so.
class ScaleCommandByHand final : public Compensator {
 public:
  explicit ScaleCommandByHand(bool declare = true) : declare_(declare) {}
  std::string_view name() const noexcept override { return "scale_by_hand"; }
  void reset() noexcept override {}
  unsigned ports() const noexcept override { return declare_ ? kCommandPort : kDrivePort; }
  void step_with_command(const LoopSignals& in, std::span<double> command, std::span<double> drive) noexcept override {
    for (int i = 0; i < in.n_tables; ++i) {
      command[3 * static_cast<std::size_t>(i)] = kEps * in.get(i, LoopSignal::kReferenceAcceleration);
      command[3 * static_cast<std::size_t>(i) + 1] = kEps * in.get(i, LoopSignal::kReferenceVelocity);
      command[3 * static_cast<std::size_t>(i) + 2] = kEps * in.get(i, LoopSignal::kReferenceDisplacement);
      drive[static_cast<std::size_t>(i)] = 0.0;
    }
  }
  std::vector<std::string> required_signals() const override { return {"reference_acceleration"}; }

 private:
  bool declare_;
};

Reference scaled(const Reference& r, double k) {
  Reference s = r;
  for (auto* v : {&s.acceleration_m_s2, &s.velocity_m_s, &s.displacement_m})
    for (double& x : *v) x *= k;
  return s;
}

double max_rel_diff(const TimeHistory& a, const TimeHistory& b, const std::string& ch) {
  const auto& x = a.channel(ch);
  const auto& y = b.channel(ch);
  double peak = 0.0, diff = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    peak = std::max(peak, std::abs(y[k]));
    diff = std::max(diff, std::abs(x[k] - y[k]));
  }
  return diff / peak;
}

TEST(CommandPort, ACommandCorrectionIsTheReferenceItShapesInEveryView) {
  const ModelParams p = Config{}.model();
  SimulationOptions o;
  const double fs = o.sample_rate_hz;
  const auto n = static_cast<std::size_t>(3.0 * fs);
  const Reference r0 = testing::sine_reference(4.0, fs, n, 0.5), r1 = testing::sine_reference(7.0, fs, n, 0.3);
  const Reference by_hand[2] = {scaled(r0, 1.0 + kEps), scaled(r1, 1.0 + kEps)}, plain[2] = {r0, r1};
  TimeHistory want, lti, hand;
  ASSERT_EQ(Simulator(p, o).run(by_hand, &want).status, RunStatus::kOk);
  ASSERT_EQ(Simulator(p, o, std::make_unique<ScaleCommand>(2, kEps, fs)).run(plain, &lti).status, RunStatus::kOk);
  ASSERT_EQ(Simulator(p, o, std::make_unique<ScaleCommandByHand>()).run(plain, &hand).status, RunStatus::kOk);
  for (const char* ch : {"table1.acceleration_m_s2", "table2.acceleration_m_s2", "table1.drive"}) {
    EXPECT_LT(max_rel_diff(lti, want, ch), 1e-12) << ch;
    EXPECT_LT(max_rel_diff(hand, want, ch), 1e-12) << ch;
  }
  // The frequency views: (1 + eps) times TVC's, continuous and digital.
  const StateSpace real = scale_realization(2, kEps);
  const ClosedLoop tvc = build_closed_loop(p), shaped = build_closed_loop(p, &real);
  const Simulator sim_tvc(p, o), sim_shaped(p, o, std::make_unique<ScaleCommand>(2, kEps, fs));
  for (double f : {1.0, 9.0, 40.0}) {
    EXPECT_LT((shaped.acceleration_frf(f) - (1.0 + kEps) * tvc.acceleration_frf(f)).norm() / tvc.acceleration_frf(f).norm(),
              1e-10)
        << f;
    EXPECT_LT((sim_shaped.digital_frf(f) - (1.0 + kEps) * sim_tvc.digital_frf(f)).norm() / sim_tvc.digital_frf(f).norm(),
              1e-10)
        << f;
  }
}

TEST(CommandPort, TheConformanceSuiteChecksTheCommandPortAndCatchesAnUndeclaredOne) {
  ConformanceOptions opt;
  opt.n_tables = {1, 2};
  const ConformanceReport good = check_conformance(
      "scale_command",
      [](const CompensatorContext& ctx) {
        return std::make_unique<ScaleCommand>(ctx.model->n_tables(), kEps, ctx.sample_rate_hz);
      },
      opt);
  EXPECT_TRUE(good.passed()) << good.text();
  EXPECT_NE(good.text().find("views agree: ok"), std::string::npos) << good.text();
  const ConformanceReport bad = check_conformance(
      "undeclared", [](const CompensatorContext&) { return std::make_unique<ScaleCommandByHand>(false); }, opt);
  EXPECT_FALSE(bad.passed());
  EXPECT_NE(bad.text().find("ports: FAILED (it writes a command correction but ports() has no kCommandPort)"),
            std::string::npos)
      << bad.text();
}

// Member 2 reads table 1's reference acceleration and TVC's drive, and drives with them.
StateSpace reader_realization() {
  StateSpace s;
  s.A = Eigen::MatrixXd::Constant(1, 1, -30.0);
  s.B.resize(1, 2);
  s.B << 1.0, 2.0;
  s.C = Eigen::MatrixXd::Constant(1, 1, 5.0);
  s.D.resize(1, 2);
  s.D << 0.01, 0.3;
  s.states = {{"reader.x", ""}};
  s.inputs = {{"table1.reference_acceleration", ""}, {"table1.tvc_drive", ""}};
  s.outputs = {{"table1.drive_correction", ""}};
  return s;
}
class Reader final : public LtiCompensator {
 public:
  explicit Reader(double fs) : LtiCompensator(reader_realization(), fs) {}
  std::string_view name() const noexcept override { return "reader"; }
};

TEST(Chain, EachMemberSeesTheSignalsAsTheMembersBeforeItLeftThemAndTheChainIsItsRealization) {
  Config cfg;
  cfg.set("array.tables=1");
  const ModelParams p = cfg.model();
  const double fs = 4096.0;
  std::vector<std::unique_ptr<Compensator>> members;
  members.push_back(std::make_unique<ScaleCommandByHand>());
  members.push_back(std::make_unique<Reader>(fs));
  CompensatorChain chain(std::move(members), p);
  EXPECT_EQ(chain.name(), "scale_by_hand+reader");
  EXPECT_EQ(chain.ports(), kCommandPort | kDrivePort);
  EXPECT_EQ(chain.realization(), nullptr);  // a member is not LTI
  // One tick by hand: the reader sees a_r (1 + eps) and TVC's drive plus K_ref dr.
  std::vector<double> s(kLoopSignalsPerTable, 0.0), cmd(3), drv(1);
  s[loop_signal_index(0, LoopSignal::kReferenceAcceleration)] = 2.0;
  s[loop_signal_index(0, LoopSignal::kReferenceVelocity)] = 0.1;
  s[loop_signal_index(0, LoopSignal::kReferenceDisplacement)] = 0.01;
  s[loop_signal_index(0, LoopSignal::kTvcDrive)] = 0.05;
  chain.step_with_command(LoopSignals{1, 0.0, 1.0 / fs, s}, cmd, drv);
  const TvcGains g = p.control_gains();
  const double a = 2.0 * (1 + kEps),
               tvc = 0.05 + g.ka_ref_s2_per_m * kEps * 2.0 + g.kv_ref_s_per_m * kEps * 0.1 + g.kd_ref_per_m * kEps * 0.01;
  Reader alone(fs);
  std::vector<double> in2(kLoopSignalsPerTable, 0.0), d2(1);
  in2[loop_signal_index(0, LoopSignal::kReferenceAcceleration)] = a;
  in2[loop_signal_index(0, LoopSignal::kTvcDrive)] = tvc;
  alone.step(LoopSignals{1, 0.0, 1.0 / fs, in2}, d2);
  EXPECT_DOUBLE_EQ(drv[0], d2[0]);
  EXPECT_DOUBLE_EQ(cmd[0], kEps * 2.0);

  // An LTI chain: stepping it is its composed discrete realization, and both views agree
  // (the conformance suite's check, on the chain).
  std::vector<std::unique_ptr<Compensator>> lti;
  lti.push_back(std::make_unique<ScaleCommand>(1, kEps, fs));
  lti.push_back(std::make_unique<Reader>(fs));
  CompensatorChain c2(std::move(lti), p);
  ASSERT_NE(c2.realization(), nullptr);
  const DiscreteRealization dr = c2.discrete_realization();
  ASSERT_NE(dr.Ad, nullptr);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(dr.Ad->rows());
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    for (double& v : s) v = normal(rng);
    c2.step_with_command(LoopSignals{1, k / fs, 1.0 / fs, s}, cmd, drv);
    Eigen::VectorXd u(static_cast<Eigen::Index>(dr.input_indices.size()));
    for (std::size_t j = 0; j < dr.input_indices.size(); ++j) u(static_cast<Eigen::Index>(j)) = s[dr.input_indices[j]];
    const Eigen::VectorXd y = (*dr.Cd) * z + (*dr.Dd) * u;
    z = (*dr.Ad) * z + (*dr.Bd) * u;
    for (Eigen::Index j = 0; j < y.size(); ++j) {
      const std::size_t t = dr.output_tables[static_cast<std::size_t>(j)];
      const int port = dr.output_ports[static_cast<std::size_t>(j)];
      const double got = port == 0 ? drv[t] : cmd[3 * t + static_cast<std::size_t>(port - 1)];
      worst = std::max(worst, std::abs(got - y(j)) / (1.0 + std::abs(y(j))));
    }
  }
  EXPECT_LT(worst, 1e-12);
  ConformanceOptions opt;
  opt.n_tables = {1};
  const ConformanceReport rep = check_conformance(
      "scale+reader",
      [](const CompensatorContext& ctx) -> std::unique_ptr<Compensator> {
        std::vector<std::unique_ptr<Compensator>> m;
        m.push_back(std::make_unique<ScaleCommand>(1, kEps, ctx.sample_rate_hz));
        m.push_back(std::make_unique<Reader>(ctx.sample_rate_hz));
        return std::make_unique<CompensatorChain>(std::move(m), *ctx.model);
      },
      opt);
  EXPECT_TRUE(rep.passed()) << rep.text();
}

TEST(Chain, LeadThenFfcFromAPluginIsTheSameLoopInTheFrequencyAndTheTimeView) {
  (void)load_plugin(SHAKEARRAY_LEAD_PLUGIN);  // example 02: "lead"
  Config c;
  c.merge_text("[[compensators]]\nname = \"lead\"\n[[compensators]]\nname = \"ffc\"\n", "chain");
  c.set("safety.fallback=false");
  const ModelParams m = c.model();
  const SimulationOptions o = c.simulation_options();
  const ConfiguredLoop loop = configured_loop(c);
  ASSERT_TRUE(loop.loop.stable());
  FrfMeasurementOptions how;
  how.duration_s = 136.0;  // 0.0625 Hz bins: the specimen's peak at 9 Hz is 0.54 Hz wide
  how.discard_s = 8.0;
  how.segment_length = 65536;
  const MeasuredFrf h1 = measure_frf(m, o, make_compensator(c, m, o.sample_rate_hz), how);
  ASSERT_EQ(h1.outputs.size(), 2u);
  for (double f : {2.0, 5.0, 9.0, 20.0, 40.0}) {
    const auto b = static_cast<std::size_t>(std::llround(f / h1.outputs[0].f_hz[1]));
    const double fb = h1.outputs[0].f_hz[b];
    const Eigen::MatrixXcd H = loop.loop.acceleration_frf(fb);
    EXPECT_NEAR(testing::db(h1.outputs[0].h[b]), testing::db(H(0, 0)), 0.5) << fb;
  }
  // The chain's conformance, with example 02's lead as its first member.
  ConformanceOptions opt;
  opt.n_tables = {2};
  const ConformanceReport rep = check_chain_conformance(registry(), {"lead", "ffc"}, opt);
  EXPECT_TRUE(rep.passed()) << rep.text();
}

// One black-box table that follows its command 5 ms late behind the given pole pairs.
Config delay_table(const std::string& pole_pairs) {
  Config c;
  for (const std::string& set : {std::string("array.tables=1"), std::string("table.model=transfer"),
                                "table.transfer.pole_pairs=" + pole_pairs, std::string("table.delay_s=0.005"),
                                std::string("specimen.model=none")})
    c.set(set);
  return c;
}

// Polynomial extrapolation (compensators/polynomial_extrapolation.hpp): its weights give a
// polynomial of its order exactly, and on the command port it advances a slow command by tau.
TEST(PolyExtrapolation, ItsWeightsExtrapolateAPolynomialOfItsOrderExactlyAndItAdvancesTheCommand) {
  for (int m = 1; m <= 5; ++m) {
    const double u = 2.7;
    const std::vector<double> l = extrapolation_weights(m, u);
    // p(x) = sum_k (k + 1) x^k, k <= m, sampled at x = 0, -1, ..., -m.
    const auto poly = [m](double x) {
      double y = 0.0;
      for (int k = m; k >= 0; --k) y = y * x + (k + 1);
      return y;
    };
    double got = 0.0;
    for (int j = 0; j <= m; ++j) got += l[static_cast<std::size_t>(j)] * poly(-j);
    EXPECT_NEAR(got, poly(u), 1e-9 * std::abs(poly(u))) << m;
  }
  const double fs = 4096.0, tau = 0.006, f = 2.0, w = 2.0 * std::numbers::pi * f;
  PolyExtrapolationParams p;
  p.delay_s = tau;
  PolynomialExtrapolation c(1, p, fs);
  EXPECT_EQ(c.ports(), kCommandPort | kDrivePort);
  std::vector<double> s(kLoopSignalsPerTable, 0.0), cmd(3), drv(1);
  double worst = 0.0;
  for (int k = 0; k < 4096; ++k) {
    const double t = k / fs;
    s[loop_signal_index(0, LoopSignal::kReferenceDisplacement)] = std::sin(w * t);
    c.step_with_command(LoopSignals{1, t, 1.0 / fs, s}, cmd, drv);
    if (k > 10) worst = std::max(worst, std::abs(std::sin(w * t) + cmd[2] - std::sin(w * (t + tau))));
    EXPECT_EQ(drv[0], 0.0);
  }
  // Lagrange's remainder for the cubic: |c| / 4! prod_{i=0..3} (u + i) T^4, c = w^4 sin.
  const double u = tau * fs;
  const double bound = std::pow(w / fs, 4) / 24.0 * u * (u + 1) * (u + 2) * (u + 3);
  EXPECT_LE(worst, 1.001 * bound);
  EXPECT_GT(worst, 0.9 * bound);  // and the error is the cubic's, not smaller by luck
}

// Adaptive inverse compensation (compensators/adaptive_inverse.hpp): without adaptation it
// is the first-order extrapolation over its delay; with it, on a table that is a pure delay
// behind fast dynamics, alpha - 1 finds that delay from a start at none.
TEST(AdaptiveInverseCompensation, FixedItIsFirstOrderExtrapolationAndAdaptingItFindsATablesDelay) {
  const ModelParams p = Config{}.model();
  SimulationOptions o;
  const auto n = static_cast<std::size_t>(4.0 * o.sample_rate_hz);
  const Reference refs[2] = {testing::sine_reference(3.0, o.sample_rate_hz, n, 1.0),
                             testing::sine_reference(5.0, o.sample_rate_hz, n, 0.7)};
  AdaptiveInverseParams fixed;
  fixed.kp = 0.0;
  fixed.ki = 0.0;
  PolyExtrapolationParams first;
  first.order = 1;
  first.delay_s = fixed.delay_s;
  TimeHistory a, b;
  ASSERT_EQ(Simulator(p, o, std::make_unique<AdaptiveInverseCompensation>(2, fixed, o.sample_rate_hz)).run(refs, &a).status,
            RunStatus::kOk);
  ASSERT_EQ(Simulator(p, o, std::make_unique<PolynomialExtrapolation>(2, first, o.sample_rate_hz)).run(refs, &b).status,
            RunStatus::kOk);
  for (const char* ch : {"table1.acceleration_m_s2", "table2.acceleration_m_s2"}) EXPECT_LT(max_rel_diff(a, b, ch), 1e-9) << ch;

  // A table that follows its command 5 ms late behind a 150 Hz pair: alpha - 1 -> 5 ms fs.
  const Config c = delay_table("[[150.0, 0.7]]");
  const ModelParams lag = c.model();
  const SimulationOptions lo = c.simulation_options();
  AdaptiveInverseParams adapt;
  adapt.delay_s = 0.0;
  adapt.kp = 200.0;
  adapt.ki = 0.0;
  auto comp = std::make_unique<AdaptiveInverseCompensation>(1, adapt, lo.sample_rate_hz);
  const AdaptiveInverseCompensation* seen = comp.get();
  Simulator sim(lag, lo, std::move(comp));
  const auto m = static_cast<std::size_t>(30.0 * lo.sample_rate_hz);
  const Reference one[1] = {testing::sine_reference(2.0, lo.sample_rate_hz, m, 1.0)};
  ASSERT_EQ(sim.run(one, nullptr).status, RunStatus::kOk);  // no log wanted (it segfaulted)
  // alpha stops where the table no longer lags: where the first-order inverse's phase,
  // atan(u w T), makes up the delay's and the pair's, w (5 ms) + atan(2 zeta (w / w_n) /
  // (1 - (w / w_n)^2)) at 2 Hz (its magnitude, sqrt(1 + (u w T)^2), is 0.3 % off 1).
  const double w = 2.0 * std::numbers::pi * 2.0, r = 2.0 / 150.0;
  const double phase = w * 0.005 + std::atan2(2.0 * 0.7 * r, 1.0 - r * r);
  EXPECT_NEAR((seen->alpha()[0] - 1.0) / lo.sample_rate_hz, std::tan(phase) / w, 0.0003);
}

// The adaptive time series compensator (compensators/ats.hpp). Fixed, it gives the
// displacement command the Taylor advance d + tau v + tau^2 / 2 a exactly, and the
// acceleration command the same advance to the backward differences' accuracy. Adapting,
// on a table that is a delay behind a 150 Hz pair (a black box: its measured motion is its
// own), driven by one sine, the least squares has one exact answer,
// 1 + j a1 w - a2 w^2 = 1 / G(j w), with G the delay and the pair's transfer function.
TEST(Ats, FixedItIsTheTaylorAdvanceAndAdaptingItFindsTheTablesInverseAtItsFrequency) {
  const double fs = 4096.0, tau = 0.006, f = 3.0, w = 2.0 * std::numbers::pi * f;
  AtsParams fixed;
  fixed.delay_s = tau;
  fixed.adapt = false;
  AdaptiveTimeSeries c(1, fixed, fs);
  EXPECT_EQ(c.ports(), kCommandPort);
  std::vector<double> s(kLoopSignalsPerTable, 0.0), cmd(3), drv(1);
  double worst_d = 0.0, worst_a = 0.0;
  for (int k = 0; k < 4096; ++k) {
    const double t = k / fs;
    s[loop_signal_index(0, LoopSignal::kReferenceDisplacement)] = std::sin(w * t);
    s[loop_signal_index(0, LoopSignal::kReferenceVelocity)] = w * std::cos(w * t);
    s[loop_signal_index(0, LoopSignal::kReferenceAcceleration)] = -w * w * std::sin(w * t);
    c.step_with_command(LoopSignals{1, t, 1.0 / fs, s}, cmd, drv);
    EXPECT_EQ(drv[0], 0.0);
    worst_d = std::max(worst_d, std::abs(cmd[2] - (tau * w * std::cos(w * t) - 0.5 * tau * tau * w * w * std::sin(w * t))));
    if (k > 2) {  // the differences need two ticks behind them
      const double exact = -w * w * (tau * w * std::cos(w * t) - 0.5 * tau * tau * w * w * std::sin(w * t));
      worst_a = std::max(worst_a, std::abs(cmd[0] - exact));
    }
  }
  EXPECT_LT(worst_d, 1e-12);
  // The backward differences lag a' by T / 2 and a'' by T: an error of about
  // tau w^4 T / 2 + (tau^2 / 2) w^5 T on a = -w^2 sin(w t).
  const double T = 1.0 / fs;
  const double bound = 1.2 * (0.5 * T * std::pow(w, 4) * tau + T * std::pow(w, 5) * 0.5 * tau * tau);
  EXPECT_LT(worst_a, bound) << worst_a;
  EXPECT_GT(worst_a, 0.5 * bound);  // and it is the differences' error, not smaller by luck

  // Two pairs: with one, the acceleration of the held command is sampled off (lab-as-plant.md).
  Config cfg = delay_table("[[150.0, 0.7], [300.0, 0.7]]");
  const ModelParams lag = cfg.model();
  const SimulationOptions lo = cfg.simulation_options();
  auto comp = std::make_unique<AdaptiveTimeSeries>(1, AtsParams{}, lo.sample_rate_hz);
  const AdaptiveTimeSeries* seen = comp.get();
  Simulator sim(lag, lo, std::move(comp));
  const auto m = static_cast<std::size_t>(20.0 * lo.sample_rate_hz);
  const Reference one[1] = {testing::sine_reference(f, lo.sample_rate_hz, m, 1.0)};
  ASSERT_EQ(sim.run(one, nullptr).status, RunStatus::kOk);
  const auto pair = [w](double hz) {
    const double wn = 2.0 * std::numbers::pi * hz;
    return wn * wn / std::complex<double>(wn * wn - w * w, 2.0 * 0.7 * wn * w);
  };
  const std::complex<double> G = std::exp(std::complex<double>(0.0, -w * 0.005)) * pair(150.0) * pair(300.0);
  const std::complex<double> inv = 1.0 / G;
  const auto [a0, a1, a2] = seen->coefficients(0);
  EXPECT_EQ(a0, 1.0);
  // a1's tolerance, two ticks: the hold's half tick, and the backward differences' half tick
  // on y' and tick on y'', which the fit sees as delay.
  EXPECT_NEAR(a1, inv.imag() / w, 2.0 / lo.sample_rate_hz) << "expected " << inv.imag() / w;
  EXPECT_NEAR(a2, (1.0 - inv.real()) / (w * w), 0.25 * std::abs((1.0 - inv.real()) / (w * w)))
      << "expected " << (1.0 - inv.real()) / (w * w);

  // On El Centro the same table, TVC-free, lags 7.5 ms (J2 22 % without compensation). The
  // adapted coefficients make up most of it; before they were made to follow the fit over
  // the window (ats.hpp), their own variation, absent from the fit, drove this run to 212 %.
  const SimulationRun none = run_simulation(cfg);
  cfg.set("compensator.name=\"ats\"");
  const SimulationRun ats = run_simulation(cfg);
  ASSERT_EQ(none.report.status, RunStatus::kOk);
  ASSERT_EQ(ats.report.status, RunStatus::kOk);
  const double j2_none = none.metrics.tables[0].acceleration.nrms_error_percent;
  const double j2_ats = ats.metrics.tables[0].acceleration.nrms_error_percent;
  EXPECT_GT(j2_none, 15.0);
  EXPECT_LT(j2_ats, 0.25 * j2_none) << j2_ats << " against " << j2_none;
}

// Minimal control synthesis (compensators/mcs.hpp): without adaptation it adds nothing; with
// it the table follows the reference model closer than TVC alone does (the model's steady
// response to a 2 Hz sine, computed here from its transfer function).
TEST(Mcs, WithoutAdaptationItIsTvcAndWithItTheTableFollowsTheReferenceModel) {
  const ModelParams p = Config{}.model();
  SimulationOptions o;
  const double fs = o.sample_rate_hz, f = 2.0, w = 2.0 * std::numbers::pi * f;
  const auto n = static_cast<std::size_t>(20.0 * fs);
  const Reference refs[2] = {testing::sine_reference(f, fs, n, 1.0), testing::sine_reference(f, fs, n, 1.0)};
  McsParams none;
  none.alpha = 0.0;
  TimeHistory tvc, off, on;
  ASSERT_EQ(Simulator(p, o).run(refs, &tvc).status, RunStatus::kOk);
  ASSERT_EQ(Simulator(p, o, std::make_unique<MinimalControlSynthesis>(2, none, fs)).run(refs, &off).status,
            RunStatus::kOk);
  EXPECT_EQ(max_rel_diff(off, tvc, "table1.acceleration_m_s2"), 0.0);
  const McsParams mcs;
  ASSERT_EQ(Simulator(p, o, std::make_unique<MinimalControlSynthesis>(2, mcs, fs)).run(refs, &on).status,
            RunStatus::kOk);
  // The model's steady response to d_r = -sin(w t) / w^2.
  const double wm = 2.0 * std::numbers::pi * mcs.model_frequency_hz;
  const std::complex<double> Hm = wm * wm / (wm * wm - w * w + std::complex<double>(0.0, 2.0 * mcs.model_damping_ratio * wm * w));
  const auto model_error = [&](const TimeHistory& h) {
    const auto& x = h.channel("table1.displacement_m");
    double e2 = 0.0, r2 = 0.0;
    for (std::size_t k = n - static_cast<std::size_t>(2.0 * fs); k < n; ++k) {
      const double t = static_cast<double>(k) / fs;
      const double xm = (-1.0 / (w * w)) * std::abs(Hm) * std::sin(w * t + std::arg(Hm));
      e2 += (x[k] - xm) * (x[k] - xm);
      r2 += xm * xm;
    }
    return std::sqrt(e2 / r2);
  };
  EXPECT_LT(model_error(on), 0.5 * model_error(tvc)) << model_error(on) << " against " << model_error(tvc);
}

}  // namespace
}  // namespace shakearray
