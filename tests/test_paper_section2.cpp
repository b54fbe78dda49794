// Paper Section 2 (Figures 3-8): the trends the paper states, checked on the numbers
// `shakearray paper` reports.
#include <gtest/gtest.h>

#include "shakearray/experiments/paper/paper.hpp"

namespace shakearray::paper {
namespace {

const Section2& section2() {
  static const Section2 s = compute_section2(Config{});
  return s;
}

const Sweep& sweep(const std::string& id) {
  for (const Sweep& s : section2().sweeps)
    if (s.id == id) return s;
  throw std::out_of_range(id);
}

// y strictly increasing (sign = +1) or decreasing (sign = -1) along the sweep.
void expect_monotonic(const Sweep& s, double sign, double (*feature)(const SweepCurve&), const char* what) {
  ASSERT_GE(s.curves.size(), 3u);
  for (std::size_t i = 1; i < s.curves.size(); ++i)
    EXPECT_GT(sign * (feature(s.curves[i]) - feature(s.curves[i - 1])), 0.0)
        << what << " between " << s.symbol << " = " << s.curves[i - 1].value << " and " << s.curves[i].value;
}

double distortion(const SweepCurve& c) { return c.features.h11_distortion_db(); }
double h12_peak(const SweepCurve& c) { return c.features.h12_peak.db; }

TEST(PaperSection2, EveryCurveHasAPeakNotchInH11AndAPeakInH12NearTheSpecimenFrequency) {
  for (const Sweep& s : section2().sweeps)
    for (const SweepCurve& c : s.curves) {
      SCOPED_TRACE(s.id + " " + std::to_string(c.value));
      ASSERT_TRUE(c.features.h11_peak.found());
      ASSERT_TRUE(c.features.h11_notch.found());
      EXPECT_GT(c.features.h11_peak.db, c.features.h11_notch.db);
      const double fp = s.id == "frequency" ? c.value : 5.0;
      EXPECT_GT(c.features.h12_peak.f_hz, 0.7 * fp);
      EXPECT_LT(c.features.h12_peak.f_hz, 1.2 * fp);
    }
}

TEST(PaperSection2, InteractionGrowsWithSpecimenMass) {  // paper Figures 3-4
  expect_monotonic(sweep("mass"), +1.0, distortion, "H11 peak-notch");
  expect_monotonic(sweep("mass"), +1.0, h12_peak, "H12 peak");
}

TEST(PaperSection2, InteractionGrowsWithSpecimenFrequency) {  // paper Figures 5-6
  expect_monotonic(sweep("frequency"), +1.0, distortion, "H11 peak-notch");
  expect_monotonic(sweep("frequency"), +1.0, h12_peak, "H12 peak");
}

TEST(PaperSection2, InteractionShrinksWithSpecimenDamping) {  // paper Figures 7-8
  expect_monotonic(sweep("damping"), -1.0, distortion, "H11 peak-notch");
  expect_monotonic(sweep("damping"), -1.0, h12_peak, "H12 peak");
}

TEST(PaperSection2, RefinedPeakIsAtLeastTheGridMaximum) {
  const Sweep& s = sweep("damping");
  const SweepCurve& c = s.curves.front();  // the sharpest peak, zeta_p = 0.01
  double grid_max = -1e9;
  for (std::size_t k = 0; k < section2().f_hz.size(); ++k) {
    const double f = section2().f_hz[k];
    if (f >= 0.4 && f <= 50.0) grid_max = std::max(grid_max, 20.0 * std::log10(std::abs(c.h12[k])));
  }
  EXPECT_GE(c.features.h12_peak.db, grid_max);
  EXPECT_LT(c.features.h12_peak.db - grid_max, 0.5);
}

}  // namespace
}  // namespace shakearray::paper
