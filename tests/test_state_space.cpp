// State-space utilities against hand-solved small systems.
#include <gtest/gtest.h>

#include <numbers>

#include <random>

#include "shakearray/core/state_space.hpp"
#include "shakearray/core/tvc.hpp"

namespace shakearray {
namespace {

// x' = a x + b u, y = c x: a first-order lag.
StateSpace first_order(double a, double b, double c, const std::string& name) {
  StateSpace s;
  s.A = Eigen::MatrixXd::Constant(1, 1, a);
  s.B = Eigen::MatrixXd::Constant(1, 1, b);
  s.C = Eigen::MatrixXd::Constant(1, 1, c);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.states = {{name + ".x", "1"}};
  s.inputs = {{name + ".u", "1"}};
  s.outputs = {{name + ".y", "1"}};
  return s;
}

TEST(StateSpace, FrequencyResponseOfFirstOrderLag) {
  const StateSpace s = first_order(-10.0, 10.0, 1.0, "lag");  // 10 / (s + 10)
  for (double f : {0.01, 1.0, 1.591549430918953, 100.0}) {
    const std::complex<double> jw(0.0, 2.0 * std::numbers::pi * f);
    const std::complex<double> expected = 10.0 / (jw + 10.0);
    EXPECT_NEAR(std::abs(frequency_response(s, f)(0, 0) - expected), 0.0, 1e-14);
  }
}

// The sparse-LU evaluator against a dense solve of the same system, on a random stable
// system with a sparse A (seeded), and its input weighting against a product.
TEST(StateSpace, FrequencyEvaluatorMatchesADenseSolve) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 40, m = 3, p = 4;
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i == j || u(rng) < 0.1) s.A(i, j) = g(rng);
  s.A.diagonal().array() -= 8.0;  // stable
  s.B = Eigen::MatrixXd::NullaryExpr(n, m, [&] { return g(rng); });
  s.C = Eigen::MatrixXd::NullaryExpr(p, n, [&] { return g(rng); });
  s.D = Eigen::MatrixXd::NullaryExpr(p, m, [&] { return g(rng); });
  for (int i = 0; i < n; ++i) s.states.push_back({"x" + std::to_string(i), "1"});
  for (int i = 0; i < m; ++i) s.inputs.push_back({"u" + std::to_string(i), "1"});
  for (int i = 0; i < p; ++i) s.outputs.push_back({"y" + std::to_string(i), "1"});
  const FrequencyEvaluator eval(s);
  Eigen::MatrixXcd W(m, 2);
  W << 1.0, std::complex<double>(0.0, 2.0), -0.5, 0.0, 0.25, 1.0;
  for (double f : {0.0, 0.01, 1.3, 100.0}) {
    const std::complex<double> jw(0.0, 2.0 * std::numbers::pi * f);
    Eigen::MatrixXcd M = -s.A.cast<std::complex<double>>();
    M.diagonal().array() += jw;
    const Eigen::MatrixXcd dense = s.C * M.fullPivLu().solve(s.B.cast<std::complex<double>>()) + s.D;
    EXPECT_LT((eval(f) - dense).norm(), 1e-12 * dense.norm()) << f;
    EXPECT_LT((eval.weighted(f, W) - dense * W).norm(), 1e-12 * dense.norm()) << f;
  }
}

TEST(StateSpace, ReferenceGeneratorResponseIsItsStateSpace) {
  for (double f : {0.05, 3.0, 250.0}) {
    const Eigen::MatrixXcd R = reference_generator_response(3, f);
    const Eigen::MatrixXcd S = frequency_response(reference_generator(3), f);
    EXPECT_LT((R - S).norm(), 1e-13 * R.norm()) << f;
  }
}

TEST(StateSpace, SeriesMultipliesTransferFunctions) {
  const StateSpace a = first_order(-1.0, 1.0, 2.0, "a");  // 2/(s+1)
  const StateSpace b = first_order(-5.0, 3.0, 1.0, "b");  // 3/(s+5)
  const StateSpace ab = series(a, b);
  EXPECT_EQ(ab.nx(), 2);
  EXPECT_EQ(ab.inputs[0].name, "a.u");
  EXPECT_EQ(ab.outputs[0].name, "b.y");
  const double f = 0.7;
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f);
  EXPECT_NEAR(std::abs(frequency_response(ab, f)(0, 0) - 6.0 / ((s + 1.0) * (s + 5.0))), 0.0, 1e-14);
}

TEST(StateSpace, CloseLoopWithStaticGainMovesThePole) {
  // Plant 1/(s+1), controller u = r - k y: closed loop pole at -(1 + k), DC gain 1/(1+k).
  const StateSpace plant = first_order(-1.0, 1.0, 1.0, "p");
  StateSpace ctrl;
  const double k = 4.0;
  ctrl.A.resize(0, 0);
  ctrl.B.resize(0, 2);
  ctrl.C.resize(1, 0);
  ctrl.D.resize(1, 2);
  ctrl.D << 1.0, -k;
  ctrl.inputs = {{"r", "1"}, {"y", "1"}};
  ctrl.outputs = {{"u", "1"}};
  const std::vector<Eigen::Index> measured{0};
  const StateSpace cl = close_loop(plant, ctrl, measured);
  const Eigen::VectorXcd p = poles(cl);
  ASSERT_EQ(p.size(), 1);
  EXPECT_NEAR(p(0).real(), -(1.0 + k), 1e-14);
  for (double f : {0.0, 0.3, 10.0}) {
    const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f);
    EXPECT_NEAR(std::abs(frequency_response(cl, f)(0, 0) - 1.0 / (s + 1.0 + k)), 0.0, 1e-15);
  }
  EXPECT_EQ(cl.inputs[0].name, "r");
}

TEST(StateSpace, CloseLoopSolvesAMeasuredFeedthroughAndRefusesASingularOne) {
  // y = P u with P = 1 / (s + 1) + 0.5 feeding through; u = r - y: y / r = P / (1 + P).
  StateSpace plant = first_order(-1.0, 1.0, 1.0, "p");
  plant.D(0, 0) += 0.5;
  StateSpace ctrl;
  ctrl.A.resize(0, 0);
  ctrl.B.resize(0, 2);
  ctrl.C.resize(1, 0);
  ctrl.D = Eigen::MatrixXd(1, 2);
  ctrl.D << 1.0, -1.0;
  ctrl.inputs = {{"r", "1"}, {"y", "1"}};
  ctrl.outputs = {{"u", "1"}};
  const std::vector<Eigen::Index> measured{0};
  const StateSpace loop = close_loop(plant, ctrl, measured);
  for (double f : {0.01, 0.2, 3.0}) {
    const std::complex<double> P = frequency_response(plant, f)(0, 0);
    EXPECT_LT(std::abs(frequency_response(loop, f)(0, 0) - P / (1.0 + P)), 1e-13 * std::abs(P / (1.0 + P)));
  }
  // u = r + 2 y: 1 - D_c D_p = 1 - 2 (0.5) = 0, an algebraic loop with no solution.
  ctrl.D << 1.0, 1.0 / plant.D(0, 0);
  EXPECT_THROW((void)close_loop(plant, ctrl, measured), std::invalid_argument);
}

TEST(StateSpace, PolesOfBadlyScaledMatrixNeedBalancing) {
  // Companion-like 2x2 with entries 1e-6 and 1e10: eigenvalues -1 +- 2j exactly after
  // the similarity diag(1, 1e8): A = [[0, 1e-8], [-5e8, -2]].
  Eigen::MatrixXd A(2, 2);
  A << 0.0, 1e-8, -5e8, -2.0;
  StateSpace s;
  s.A = A;
  s.B = Eigen::MatrixXd::Zero(2, 0);
  s.C = Eigen::MatrixXd::Zero(0, 2);
  s.D = Eigen::MatrixXd::Zero(0, 0);
  s.states = {{"a", "1"}, {"b", "1"}};
  const Eigen::VectorXcd p = poles(s);
  ASSERT_EQ(p.size(), 2);
  for (const auto& z : p) {
    EXPECT_NEAR(z.real(), -1.0, 1e-9);
    EXPECT_NEAR(std::abs(z.imag()), 2.0, 1e-9);
  }
}

TEST(StateSpace, LogFrequenciesSpanTheRangeEvenlyInLog) {
  const auto f = log_frequencies(0.1, 1000.0, 5);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_DOUBLE_EQ(f.front(), 0.1);
  EXPECT_NEAR(f[1], 1.0, 1e-12);
  EXPECT_NEAR(f.back(), 1000.0, 1e-9);
  EXPECT_THROW((void)log_frequencies(0.0, 10.0, 5), std::invalid_argument);
}

}  // namespace
}  // namespace shakearray
