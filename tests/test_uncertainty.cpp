// Standard errors that allow for residuals that are not white (identify/fit.hpp,
// std_robust): over seeds, the interval of a model whose noise is coloured, where the
// classical error assumes white, covers the truth near its stated rate.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "shakearray/identify/fit.hpp"

namespace shakearray {
namespace {

// y = g u + e, with u and e both AR(1) at 0.9: the gain fitted by least squares, whose
// white-noise error is far too small (the scores u e are correlated over ~10 samples).
struct GainResiduals {
  const std::vector<double>* u;
  const std::vector<double>* y;
  [[nodiscard]] std::size_t count() const { return u->size(); }
  template <class T>
  bool operator()(const T* v, T* r) const {
    for (std::size_t k = 0; k < u->size(); ++k) r[k] = v[0] * T((*u)[k]) - T((*y)[k]);
    return true;
  }
};

std::vector<double> ar1(std::size_t n, double rho, double scale, std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  std::vector<double> x(n, 0.0);
  for (std::size_t t = 1; t < n; ++t) x[t] = rho * x[t - 1] + scale * g(rng);
  return x;
}

struct Coverage {
  double classical = 0.0, robust = 0.0;
};

Coverage coverage(double rho, int seeds) {
  constexpr double kTruth = 2.0;
  constexpr std::size_t kN = 4000;
  int classical = 0, robust = 0;
  identify::ParameterSpec gain{"gain", "1", 1.0, -10.0, 10.0, false, 1.0};
  for (int seed = 0; seed < seeds; ++seed) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) + 1);
    const std::vector<double> u = ar1(kN, rho, 1.0, rng), e = ar1(kN, rho, 0.5, rng);
    std::vector<double> y(kN);
    for (std::size_t k = 0; k < kN; ++k) y[k] = kTruth * u[k] + e[k];
    const GainResiduals r{&u, &y};
    const identify::SolveOutcome o = identify::solve(r, {gain}, {});
    const identify::FitParameter& p = o.parameters.at(0);
    classical += std::abs(p.value - kTruth) <= 1.96 * p.std;
    robust += std::abs(p.value - kTruth) <= 1.96 * p.std_robust;
  }
  return {static_cast<double>(classical) / seeds, static_cast<double>(robust) / seeds};
}

TEST(Uncertainty, TheRobustIntervalCoversTheTruthNearItsRateWhereTheClassicalDoesNot) {
  const Coverage c = coverage(0.9, 300);
  std::printf("coverage of a nominal 95 %% interval over 300 seeds: classical %.3f, robust %.3f\n", c.classical, c.robust);
  // Measured: classical 0.45, robust 0.92 (the overlapping-batch sandwich is a little short
  // with about 4000 / 95 blocks' worth of information).
  EXPECT_LT(c.classical, 0.6);
  EXPECT_GT(c.robust, 0.88);
  EXPECT_LT(c.robust, 0.99);
}

TEST(Uncertainty, WithWhiteResidualsBothErrorsAgree) {
  const Coverage c = coverage(0.0, 200);
  EXPECT_GT(c.classical, 0.90);
  EXPECT_GT(c.robust, 0.90);
  // And on one record, the two within 15 %.
  std::mt19937_64 rng(7);
  const std::vector<double> u = ar1(4000, 0.0, 1.0, rng), e = ar1(4000, 0.0, 0.5, rng);
  std::vector<double> y(4000);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = 2.0 * u[k] + e[k];
  const GainResiduals r{&u, &y};
  const identify::SolveOutcome o = identify::solve(r, {{"gain", "1", 1.0, -10.0, 10.0, false, 1.0}}, {});
  EXPECT_NEAR(o.parameters[0].std_robust / o.parameters[0].std, 1.0, 0.15);
}

}  // namespace
}  // namespace shakearray
