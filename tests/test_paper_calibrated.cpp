// The calibrated TVC: configs/paper_calibrated.toml meets the targets of
// configs/paper_calibration.toml, checked on paths independent of the tuning's (paper eq. 11
// on a dense grid for H11 and H12, the state-space loop for the bare table and the poles),
// and the paper reports it beside the designed TVC.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "shakearray/core/analytic.hpp"
#include "shakearray/core/frf_features.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/experiments/paper/paper.hpp"
#include "shakearray/tune/loop_measures.hpp"

namespace shakearray::paper {
namespace {

double db(std::complex<double> h) { return 20.0 * std::log10(std::abs(h)); }

TEST(Calibrated, ThePresetMeetsTheCalibrationsTargetsWithinHalfADecibel) {
  // The targets, from the calibration that found the preset.
  Config calibration;
  calibration.merge_file(std::filesystem::path(SHAKEARRAY_SOURCE_DIR) / "configs" / "paper_calibration.toml");
  const tune::TuneOptions t = tune::read_tune_options(calibration);
  ASSERT_EQ(t.match_features, std::vector<std::string>{"h12_peak_db"});
  ASSERT_EQ(t.match_targets, std::vector<double>{7.0});  // the paper's Figure 12
  ASSERT_EQ(t.max_bare_deviation_db, 3.0);

  const Config c = with_calibrated_tvc(Config{});
  const ModelParams model = c.model();
  ASSERT_NE(model.tvc.kd_fb_per_m, Config{}.model().tvc.kd_fb_per_m);  // the preset's gains are in
  const double fp = model.lumped->natural_frequency_hz;

  // H12 and H11 from paper eq. (11), 20000 log-spaced points over 0.4-50 Hz.
  const std::vector<double> f = log_frequencies(0.4, 50.0, 20000);
  std::vector<double> m11, m12;
  for (double fk : f) {
    const auto r = analytic::paper_eq11(model.tables[0], *model.lumped, model.tvc, {0.0, 2.0 * std::numbers::pi * fk});
    m11.push_back(db(r.h11));
    m12.push_back(db(r.h12));
  }
  const FrfExtremum peak12 = max_in_band(f, m12, 0.4, 50.0);
  EXPECT_NEAR(peak12.db, t.match_targets[0], 0.5);
  // Near the specimen frequency: the coupled mode, within 10 % of f_p.
  EXPECT_NEAR(peak12.f_hz, fp, 0.1 * fp);
  // H11's peak-notch at f_p (Figure 11): a local peak below a local notch, the notch within
  // 5 % of f_p.
  const FrfExtremum peak11 = highest_local_peak(f, m11, 0.5 * fp, 2.0 * fp);
  const FrfExtremum notch11 = deepest_notch(f, m11, 0.5 * fp, 2.0 * fp);
  ASSERT_TRUE(peak11.found() && notch11.found());
  EXPECT_LT(peak11.f_hz, notch11.f_hz);
  EXPECT_NEAR(notch11.f_hz, fp, 0.05 * fp);
  EXPECT_GT(peak11.db - notch11.db, 6.0);

  // The bare table within +-3 dB over 0.4-50 Hz (state-space loop, same dense grid).
  const ClosedLoop bare = build_closed_loop(c.without_specimen().model());
  double worst = 0.0;
  for (double fk : f) worst = std::max(worst, std::abs(db(bare.acceleration_frf(fk)(0, 0))));
  EXPECT_LE(worst, t.max_bare_deviation_db);

  // Stable, with the stated least damping ratio, with and without the specimen.
  const ClosedLoop loaded = build_closed_loop(model);
  for (const auto& p : loaded.loop_poles) EXPECT_LT(p.real(), 0.0);
  EXPECT_GE(tune::least_damping(loaded.loop_poles).least_ratio, t.min_damping_ratio);
  for (const auto& p : bare.loop_poles) EXPECT_LT(p.real(), 0.0);
}

TEST(Calibrated, TheCalibratedSectionIsThePapersSectionsOnTheCalibratedGains) {
  const Config base;
  const CalibratedSection cal = compute_calibrated_section(base);
  ASSERT_TRUE(cal.failure.empty()) << cal.failure;
  ASSERT_TRUE(cal.has_section2) << cal.section2_failure;
  // The same computations as the designed column, on the configuration with the preset.
  const Config c = with_calibrated_tvc(base);
  EXPECT_EQ(cal.model.model.tvc.ka_fb_s2_per_m, c.model().tvc.ka_fb_s2_per_m);
  const std::vector<double> f = log_frequencies(0.1, 100.0, 1500);
  EXPECT_NEAR(cal.model.section4_tvc.h12_peak.db, compute_curve(c, f, 0.0).features.h12_peak.db, 1e-9);
  // H12 at f_p under TVC in the headline, against eq. (11) at the grid point nearest f_p.
  const double fp = cal.compensation.fp_hz;
  double nearest = cal.compensation.f_hz.front();
  for (double x : cal.compensation.f_hz)
    if (std::abs(x - fp) < std::abs(nearest - fp)) nearest = x;
  const ModelParams m = c.model();
  EXPECT_NEAR(cal.compensation.headline.h12_tvc_at_fp_db,
              db(analytic::paper_eq11(m.tables[0], *m.lumped, m.tvc, {0.0, 2.0 * std::numbers::pi * nearest}).h12),
              1e-6);
  // The El Centro runs are the calibrated loop's: with the specimen, the stronger interaction
  // tracks worse than the bare table under the same TVC.
  EXPECT_GT(cal.compensation.headline.j2_tvc_pct, cal.compensation.headline.j2_bare_pct);
}

TEST(Calibrated, APresetThatLeavesTheLoopUnstableIsReportedNotThrown) {
  // A specimen 17 times heavier on the calibrated loop: unstable, named in the section, and
  // compute_calibrated_section returns.
  Config base;
  base.set("specimen.mass_kg=200000.0");
  const CalibratedSection cal = compute_calibrated_section(base);
  EXPECT_NE(cal.failure.find("unstable"), std::string::npos) << cal.failure;
}

}  // namespace
}  // namespace shakearray::paper
