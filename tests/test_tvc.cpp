// The three-variable controller: its design, the placed poles, and the bare table's FRF.
#include <gtest/gtest.h>

#include <cmath>

#include "shakearray/core/loop.hpp"
#include "shakearray/core/tvc.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;

TEST(TvcDesign, DefaultConfigGainsAreTheDesignOutput) {
  const ModelParams p = model_with();
  const TvcGains g = design_tvc(p.tables[0], TvcDesignTargets{});
  // default.toml prints 5 significant digits.
  auto close = [](double a, double b) { return std::abs(a - b) <= 5e-5 * std::abs(b); };
  EXPECT_TRUE(close(p.tvc.ka_ref_s2_per_m, g.ka_ref_s2_per_m)) << g.ka_ref_s2_per_m;
  EXPECT_TRUE(close(p.tvc.kv_ref_s_per_m, g.kv_ref_s_per_m)) << g.kv_ref_s_per_m;
  EXPECT_TRUE(close(p.tvc.kd_ref_per_m, g.kd_ref_per_m)) << g.kd_ref_per_m;
  EXPECT_TRUE(close(p.tvc.ka_fb_s2_per_m, g.ka_fb_s2_per_m)) << g.ka_fb_s2_per_m;
  EXPECT_TRUE(close(p.tvc.kv_fb_s_per_m, g.kv_fb_s_per_m)) << g.kv_fb_s_per_m;
  EXPECT_TRUE(close(p.tvc.kd_fb_per_m, g.kd_fb_per_m)) << g.kd_fb_per_m;
}

// The design solves chi(lambda) = 0 from the transfer-function form; the state-space
// assembly is independent of it. The placed poles must be eigenvalues of the loop.
TEST(TvcDesign, PlacedPolesAreEigenvaluesOfTheAssembledBareLoop) {
  for (const TvcDesignTargets t :
       {TvcDesignTargets{}, TvcDesignTargets{1.0, 30.0, 0.7}, TvcDesignTargets{5.0, 35.0, 0.8}}) {
    ModelParams p = model_with({"specimen.model=none", "array.tables=1"});
    p.tvc = design_tvc(p.tables[0], t);
    const ClosedLoop loop = build_closed_loop(p);
    const double wc = 2.0 * std::numbers::pi * t.pair_frequency_hz;
    const std::complex<double> pair(-t.pair_damping_ratio * wc,
                                    wc * std::sqrt(1.0 - std::pow(t.pair_damping_ratio, 2)));
    const std::complex<double> real(-2.0 * std::numbers::pi * t.displacement_pole_hz, 0.0);
    for (const auto target : {pair, std::conj(pair), real}) {
      double nearest = 1e300;
      for (const auto& z : loop.loop_poles) nearest = std::min(nearest, std::abs(z - target));
      EXPECT_LT(nearest, 1e-6 * std::abs(target)) << describe_pole(target);
    }
    EXPECT_TRUE(loop.stable());
  }
}

TEST(TvcDesign, BareTableAccelerationFrfIsWithin3dBFrom0p4To50Hz) {
  const ClosedLoop loop = build_closed_loop(model_with({"specimen.model=none"}));
  ASSERT_TRUE(loop.stable());
  double lo = 1e9, hi = -1e9;
  for (double f : log_frequencies(0.4, 50.0, 500)) {
    const double db = 20.0 * std::log10(std::abs(loop.acceleration_frf(f)(0, 0)));
    lo = std::min(lo, db);
    hi = std::max(hi, db);
  }
  EXPECT_GT(lo, -3.0);
  EXPECT_LT(hi, 3.0);
  for (const auto& z : loop.loop_poles) EXPECT_GT(-z.real() / std::abs(z), 0.6) << describe_pole(z);
  // and it is not trivially flat: the valve and sensor lags show by 50 Hz
  EXPECT_GT(hi - lo, 0.5);
}

TEST(TvcDesign, ReferenceGainsInvertTheRigidTableAtLowFrequency) {
  const ClosedLoop loop = build_closed_loop(model_with({"specimen.model=none"}));
  const std::complex<double> h = loop.acceleration_frf(0.01)(0, 0);
  EXPECT_NEAR(std::abs(h), 1.0, 1e-3);
  EXPECT_NEAR(std::arg(h), 0.0, 1e-2);
}

TEST(TvcDesign, RejectsDampingRatioOutsideTheOpenUnitInterval) {
  TvcDesignTargets t;
  t.pair_damping_ratio = 1.0;
  EXPECT_THROW((void)design_tvc(TableParams{}, t), std::invalid_argument);
}

TEST(Stability, TooMuchAccelerationFeedbackIsRefusedNamingThePoles) {
  const ClosedLoop loop = build_closed_loop(model_with({"tvc.ka_fb_s2_per_m=0.05"}));
  EXPECT_FALSE(loop.stable());
  try {
    require_stable(loop);
    FAIL() << "an unstable loop was accepted";
  } catch (const UnstableLoopError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("unstable closed loop"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rad/s"), std::string::npos) << msg;
    EXPECT_NE(msg.find("Hz"), std::string::npos) << msg;
  }
}

std::string stability_error(const ClosedLoop& loop) {
  try {
    require_stable(loop);
  } catch (const UnstableLoopError& e) {
    return e.what();
  }
  return "";
}

TEST(Stability, ANonFinitePoleNeverCountsAsStable) {
  ClosedLoop loop;
  loop.loop_poles = Eigen::VectorXcd::Constant(2, std::complex<double>(-1.0, 0.0));
  EXPECT_TRUE(loop.stable());
  loop.loop_poles(1) = std::complex<double>(std::nan(""), 0.0);
  EXPECT_FALSE(loop.stable());
  EXPECT_EQ(stability_error(loop),
            "the closed loop's poles are not finite (1 of them): a parameter is far outside any physical range");
}

TEST(Stability, APoleAtTheOriginIsOnTheImaginaryAxisNotInTheRightHalfPlane) {
  ClosedLoop loop;
  loop.loop_poles = Eigen::VectorXcd::Constant(2, std::complex<double>(-1.0, 0.0));
  loop.loop_poles(0) = std::complex<double>(0.0, 0.0);
  EXPECT_EQ(stability_error(loop), "unstable closed loop: 1 pole(s) on the imaginary axis: +0 rad/s (0 Hz)");
}

TEST(Stability, HugeGainsAreRefusedAsNonFiniteInsteadOfPassingAsStable) {
  // A TVC gain of 1e308 overflows the loop matrix: refused as such, never "all stable".
  EXPECT_THROW((void)build_closed_loop(model_with({"tvc.kv_fb_s_per_m=1e308"})), UnstableLoopError);
}

}  // namespace
}  // namespace shakearray
