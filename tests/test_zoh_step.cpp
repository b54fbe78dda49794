// The structured zero-order-hold step (core/zoh_step.hpp) against the dense product it
// replaces, and a 64-table run against the digital loop's own frequency view.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "shakearray/core/plant.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/core/zoh_step.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;
using cd = std::complex<double>;

ZohStep step_for(const ModelParams& p, double T, ZohStep::Form form) {
  std::vector<int> input_block;
  for (int i = 0; i < p.n_tables(); ++i) input_block.push_back(i);
  return ZohStep(plant_state_space(p), T, plant_state_blocks(p), input_block, form);
}

TEST(ZohStep, TwoTablesKeepTheDenseProductSixteenTakeTheStructuredOne) {
  EXPECT_FALSE(step_for(model_with(), 1.0 / 4096, ZohStep::Form::kAuto).structured());
  const ZohStep sixteen = step_for(model_with({"array.tables=16"}), 1.0 / 4096, ZohStep::Form::kAuto);
  EXPECT_TRUE(sixteen.structured());
  EXPECT_EQ(sixteen.tie_rank(), 4);
}

// 5000 steps of the open plant under a random drive: the structured form
// against the dense one, in balanced units (each state relative to its own scale).
TEST(ZohStep, SixtyFourTablesStructuredEqualsDense) {
  for (const char* specimen : {"specimen.model=lumped", R"(specimen.attached_to=["table1","table2","table40"])"}) {
    const ModelParams p = model_with({"array.tables=64", specimen});
    const double T = 1.0 / 4096;
    const ZohStep fast = step_for(p, T, ZohStep::Form::kAuto), dense = step_for(p, T, ZohStep::Form::kDense);
    ASSERT_TRUE(fast.structured()) << specimen;
    EXPECT_LE(fast.tie_rank(), 8) << specimen;
    const Eigen::VectorXd scale = balancing_scale(plant_state_space(p).A);
    const Eigen::Index n = dense.phi().rows();
    std::mt19937_64 rng(11);
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::VectorXd x = Eigen::VectorXd::NullaryExpr(n, [&] { return g(rng); }).cwiseProduct(scale);
    Eigen::VectorXd xs = x, xd = x, ys(n), yd(n), u(64);
    double worst = 0.0;
    for (int k = 0; k < 5000; ++k) {
      for (Eigen::Index i = 0; i < 64; ++i) u(i) = 0.01 * g(rng);
      fast.apply(xs, u, &ys);
      dense.apply(xd, u, &yd);
      xs.swap(ys);
      xd.swap(yd);
      const double d = (xs - xd).cwiseQuotient(scale).norm() / xd.cwiseQuotient(scale).norm();
      if (!(d <= worst)) worst = d;  // a NaN is kept, and fails below
    }
    EXPECT_LT(worst, 1e-10) << specimen;
    std::printf("%s: tie rank %ld, worst relative difference %.3g\n", specimen, static_cast<long>(fast.tie_rank()),
                worst);
  }
}

// 64 tables on one specimen, a 5 Hz sine on table 1: the run in steady state against the
// digital loop's frequency view (the dense transition matrix, solved per frequency).
TEST(ZohStep, SixtyFourTableRunMatchesTheDigitalFrequencyView) {
  const ModelParams p = model_with({"array.tables=64"});
  const SimulationOptions o;
  Simulator sim(p, o);
  const double f = 5.0;
  const auto n = static_cast<std::size_t>(o.sample_rate_hz * 8.0);
  std::vector<Reference> refs(64, testing::at_rest(o.sample_rate_hz, n));
  refs[0] = testing::sine_reference(f, o.sample_rate_hz, n);
  TimeHistory log;
  ASSERT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
  const Eigen::MatrixXcd Hd = sim.digital_frf(f);
  for (int i : {0, 1, 63}) {
    const std::vector<double> y = log.channel(channel_name(i, Channel::kAcceleration));
    // Phasor over the last 3 s (15 whole periods).
    const std::size_t m = static_cast<std::size_t>(3.0 * o.sample_rate_hz), s0 = y.size() - m;
    cd h(0.0, 0.0);
    for (std::size_t k = s0; k < y.size(); ++k) {
      const double w = 2.0 * std::numbers::pi * f * static_cast<double>(k) / o.sample_rate_hz;
      h += y[k] * cd(std::sin(w), std::cos(w));
    }
    h *= 2.0 / static_cast<double>(m);
    EXPECT_LT(std::abs(h - Hd(i, 0)), 2e-3 * std::abs(Hd(i, 0))) << "table " << i + 1;
  }
}

}  // namespace
}  // namespace shakearray
