// Closed-loop records (identify.hpp, FitCommon::reference): on a synthetic record taken in a
// displacement loop that feeds its sensor noise back into the drive, output error from the
// drive is biased; the two-stage method (the drive projected onto the reference first) is
// not.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace shakearray {
namespace {

identify::FitResult fit(const identify::LabRecord& rec, const std::string& reference) {
  identify::TransferSpec t;
  t.poles = 2;
  t.common.input = "u";
  t.common.outputs = {"y"};
  t.common.band_lo_hz = 0.5;
  t.common.band_hi_hz = 40.0;
  t.common.segment_s = 4.0;
  t.common.domain = identify::Domain::kTime;
  t.common.reference = reference;
  return identify::fit_transfer(rec, t);
}

double relative_error(double got, double want) { return std::abs(got - want) / std::abs(want); }

TEST(ClosedLoop, TheTwoStageFitIsUnbiasedWhereOutputErrorIsNot) {
  identify::SyntheticClosedLoop s;
  const identify::LabRecord rec = identify::synthetic_closed_loop_record(s);
  const identify::FitResult oe = fit(rec, "");
  const identify::FitResult two = fit(rec, "r");
  ASSERT_TRUE(oe.solve.converged);
  ASSERT_TRUE(two.solve.converged);
  ASSERT_TRUE(oe.transfer && two.transfer);
  ASSERT_EQ(oe.transfer->poles.size(), 1u);
  ASSERT_EQ(two.transfer->poles.size(), 1u);
  const double oe_gain = relative_error(oe.transfer->gain, s.gain);
  const double oe_freq = relative_error(oe.transfer->poles[0].frequency_hz, s.frequency_hz);
  const double oe_zeta = relative_error(oe.transfer->poles[0].damping_ratio, s.damping_ratio);
  std::printf("output error: gain %+.2f %%, pole %+.2f %%, damping %+.2f %%\n", 100.0 * (oe.transfer->gain / s.gain - 1.0),
              100.0 * (oe.transfer->poles[0].frequency_hz / s.frequency_hz - 1.0),
              100.0 * (oe.transfer->poles[0].damping_ratio / s.damping_ratio - 1.0));
  std::printf("two-stage:    gain %+.2f %%, pole %+.2f %%, damping %+.2f %%\n", 100.0 * (two.transfer->gain / s.gain - 1.0),
              100.0 * (two.transfer->poles[0].frequency_hz / s.frequency_hz - 1.0),
              100.0 * (two.transfer->poles[0].damping_ratio / s.damping_ratio - 1.0));
  // Output error more than 5 % off in at least one of them; the two-stage fit within 2 % in all.
  EXPECT_GT(std::max({oe_gain, oe_freq, oe_zeta}), 0.05);
  EXPECT_LT(relative_error(two.transfer->gain, s.gain), 0.02);
  EXPECT_LT(relative_error(two.transfer->poles[0].frequency_hz, s.frequency_hz), 0.02);
  EXPECT_LT(relative_error(two.transfer->poles[0].damping_ratio, s.damping_ratio), 0.02);
  EXPECT_NEAR(two.transfer->delay_s, s.delay_samples / s.fs_hz, 0.5 / s.fs_hz);
}

TEST(ClosedLoop, AReferenceThatIsTheInputOrMissingIsRefused) {
  const identify::LabRecord rec = identify::synthetic_closed_loop_record({});
  EXPECT_THROW((void)fit(rec, "u"), identify::LabDataError);
  EXPECT_THROW((void)fit(rec, "nothing"), identify::LabDataError);
}

}  // namespace
}  // namespace shakearray
