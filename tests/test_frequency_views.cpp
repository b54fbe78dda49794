// One model, two views: the analytic transfer matrices (paper eq. 10-11 and their
// N-table form) against the state-space realization assembled from the blocks.
#include <gtest/gtest.h>

#include "shakearray/core/analytic.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/plant.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::jw;
using testing::model_with;
using testing::rel_err;
using cd = std::complex<double>;

constexpr double kTol = 1e-9;  // the views agree to relative 1e-9 from 0.1 to 200 Hz

double worst_eq11_error(const ModelParams& p) {
  const ClosedLoop loop = build_closed_loop(p);
  double worst = 0.0;
  for (double f : log_frequencies(0.1, 200.0, 400)) {
    const Eigen::MatrixXcd H = loop.acceleration_frf(f);
    const auto a = analytic::paper_eq11(p.tables[0], *p.lumped, p.tvc, jw(f));
    for (cd h : {H(0, 0), H(1, 1)}) worst = std::max(worst, rel_err(h, a.h11));
    for (cd h : {H(0, 1), H(1, 0)}) worst = std::max(worst, rel_err(h, a.h12));
  }
  return worst;
}

TEST(FrequencyViews, PaperEq11MatchesStateSpaceForTheDefaultLoop) { EXPECT_LT(worst_eq11_error(model_with()), kTol); }

TEST(FrequencyViews, PaperEq11MatchesStateSpaceAcrossSpecimensAndHydraulics) {
  const std::vector<std::vector<std::string>> cases{
      {"specimen.mass_kg=4000", "specimen.natural_frequency_hz=5", "specimen.damping_ratio=0.035"},
      {"specimen.mass_kg=20000", "specimen.natural_frequency_hz=3"},
      {"specimen.natural_frequency_hz=15", "specimen.damping_ratio=0.2"},
      {"specimen.damping_ratio=0"},
      {"table.leakage_coefficient_m5_per_n_s=1e-11", "table.flow_gain_m3_per_s=0.02"},
      {"valve.natural_frequency_hz=80", "sensor.damping_ratio=0.5"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.front());
    EXPECT_LT(worst_eq11_error(model_with(c)), kTol);
  }
}

TEST(FrequencyViews, NTableAnalyticFormReducesToEq11ForTwoTables) {
  const ModelParams p = model_with();
  for (double f : {0.1, 1.0, 9.0, 50.0, 200.0}) {
    const Eigen::MatrixXcd H = analytic::lumped_transfer_matrix(p, jw(f));
    const auto a = analytic::paper_eq11(p.tables[0], *p.lumped, p.tvc, jw(f));
    EXPECT_LT(rel_err(H(0, 0), a.h11), 1e-12);
    EXPECT_LT(rel_err(H(0, 1), a.h12), 1e-12);
  }
}

// Single table with a single-DOF specimen, written independently from the textbook
// apparent mass of a base-excited oscillator, m_app = M_p (cs + k) / (M_p s^2 + cs + k):
//   H = (k_q G_sv / A_p) G_3 / (1/s + G_2 (M_T + m_app) + (k_q G_sv / A_p) G_4).
cd single_table_reference(const ModelParams& p, double f) {
  const TableParams& t = p.tables[0];
  const LumpedSpecimen& ls = *p.lumped;
  const cd s = jw(f);
  auto lowpass = [&](const SecondOrderParams& q) {
    const double w = 2.0 * std::numbers::pi * q.natural_frequency_hz;
    return w * w / (s * s + 2.0 * q.damping_ratio * w * s + w * w);
  };
  const double k = ls.mass_kg * std::pow(2.0 * std::numbers::pi * ls.natural_frequency_hz, 2);  // one table: k = M w^2
  const double c = ls.damping_ratio * 2.0 * std::sqrt(k * ls.mass_kg);                          // c = 2 zeta sqrt(k M)
  const cd m_app = ls.mass_kg * (c * s + k) / (ls.mass_kg * s * s + c * s + k);
  const cd g2 = (t.oil_volume_m3 * s / (4.0 * t.bulk_modulus_pa) + t.flow_pressure_coefficient_m5_per_n_s +
                 t.leakage_coefficient_m5_per_n_s) /
                (t.piston_area_m2 * t.piston_area_m2);
  const TvcGains& g = p.tvc;
  const cd g3 = g.ka_ref_s2_per_m + g.kv_ref_s_per_m / s + g.kd_ref_per_m / (s * s);
  const cd g4 = lowpass(t.sensor) * (g.ka_fb_s2_per_m + g.kv_fb_s_per_m / s + g.kd_fb_per_m / (s * s));
  const cd kv = t.flow_gain_m3_per_s * lowpass(t.valve) / t.piston_area_m2;
  return kv * g3 / (1.0 / s + g2 * (t.mass_kg + m_app) + kv * g4);
}

TEST(FrequencyViews, SingleTableMatchesTheApparentMassFormula) {
  const ModelParams p = model_with({"array.tables=1"});
  ASSERT_EQ(p.lumped->tables.size(), 1u);
  const ClosedLoop loop = build_closed_loop(p);
  ASSERT_TRUE(loop.stable());
  for (double f : log_frequencies(0.1, 200.0, 200)) {
    const cd ref = single_table_reference(p, f);
    EXPECT_LT(rel_err(loop.acceleration_frf(f)(0, 0), ref), kTol) << "f = " << f;
    EXPECT_LT(rel_err(analytic::lumped_transfer_matrix(p, jw(f))(0, 0), ref), 1e-12) << "f = " << f;
  }
}

TEST(FrequencyViews, ThreeTablesMatchTheNTableAnalyticForm) {
  const ModelParams p = model_with({"array.tables=3"});
  const ClosedLoop loop = build_closed_loop(p);
  ASSERT_TRUE(loop.stable());
  EXPECT_EQ(loop.loop_poles.size(), 3 * kStatesPerTable + 2);
  for (double f : log_frequencies(0.1, 200.0, 200)) {
    const Eigen::MatrixXcd H = loop.acceleration_frf(f);
    const Eigen::MatrixXcd A = analytic::lumped_transfer_matrix(p, jw(f));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_LT(rel_err(H(i, j), A(i, j)), kTol) << "H" << i + 1 << j + 1 << " f=" << f;
    // Identical tables on a symmetric specimen: every cross term is the same.
    EXPECT_LT(rel_err(H(0, 1), H(2, 1)), 1e-9);
    EXPECT_LT(rel_err(H(0, 2), H(1, 0)), 1e-9);
  }
}

// Scale: 64 tables on one specimen, 578 loop states, against the analytic N-table
// form.
TEST(FrequencyViews, SixtyFourTablesMatchTheNTableAnalyticForm) {
  const ModelParams p = model_with({"array.tables=64"});
  const ClosedLoop loop = build_closed_loop(p);
  ASSERT_TRUE(loop.stable());
  EXPECT_EQ(loop.loop_poles.size(), 64 * kStatesPerTable + 2);
  for (double f : {0.1, 2.0, 8.5, 40.0, 200.0}) {
    const Eigen::MatrixXcd H = loop.acceleration_frf(f);
    const Eigen::MatrixXcd A = analytic::lumped_transfer_matrix(p, jw(f));
    double worst = 0.0;
    for (int i = 0; i < 64; ++i)
      for (int j = 0; j < 64; ++j) worst = std::max(worst, rel_err(H(i, j), A(i, j)));
    EXPECT_LT(worst, kTol) << "f=" << f;
  }
}

TEST(FrequencyViews, ThreeTablesWithSpecimenOnTwoLeaveTheThirdUncoupled) {
  const ModelParams p = model_with({"array.tables=3", R"(specimen.attached_to=["table1","table3"])"});
  const ClosedLoop loop = build_closed_loop(p);
  for (double f : {0.5, 5.0, 9.0, 40.0}) {
    const Eigen::MatrixXcd H = loop.acceleration_frf(f);
    const Eigen::MatrixXcd A = analytic::lumped_transfer_matrix(p, jw(f));
    EXPECT_LT(std::abs(H(1, 0)), 1e-12 * std::abs(H(0, 0)));
    EXPECT_LT(rel_err(H(0, 2), A(0, 2)), kTol);
    EXPECT_LT(rel_err(H(1, 1), A(1, 1)), kTol);
  }
}

TEST(FrequencyViews, MatrixSpecimenEqualsTheLumpedOne) {
  const ModelParams lumped = model_with();
  const double k = lumped.lumped->stiffness_n_per_m(), c = lumped.lumped->damping_n_s_per_m();
  auto mat = [](double x) {
    return "[[" + std::to_string(2 * x) + "," + std::to_string(-x) + "," + std::to_string(-x) + "],[" +
           std::to_string(-x) + "," + std::to_string(x) + ",0],[" + std::to_string(-x) + ",0," + std::to_string(x) +
           "]]";
  };
  const ModelParams general =
      model_with({"specimen.model=matrices", R"(specimen.dofs=["deck"])", R"(specimen.attachments=["table1","table2"])",
                  "specimen.mass_matrix_kg=[[12000]]", "specimen.stiffness_matrix_n_per_m=" + mat(k),
                  "specimen.damping_matrix_n_s_per_m=" + mat(c)});
  const ClosedLoop a = build_closed_loop(lumped), b = build_closed_loop(general);
  for (double f : {0.3, 9.0, 30.0}) {
    const Eigen::MatrixXcd Ha = a.acceleration_frf(f), Hb = b.acceleration_frf(f);
    // std::to_string keeps 6 decimals of k ~ 1.9e7 N/m: agreement to ~1e-10 relative.
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) EXPECT_LT(rel_err(Hb(i, j), Ha(i, j)), 1e-8);
  }
}

TEST(FrequencyViews, BareTablesDoNotInteract) {
  const ModelParams p = model_with({"specimen.model=none"});
  const ClosedLoop loop = build_closed_loop(p);
  const Eigen::MatrixXcd H = loop.acceleration_frf(9.0);
  EXPECT_EQ(H(0, 1), cd(0.0));
  EXPECT_LT(testing::rel_err(H(1, 1), H(0, 0)), 1e-12);
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

// freq's grid of many points goes through the modal form (loop_frequency_response, checked
// at kModalChecks frequencies against the exact evaluator); at every one of its 2000 points
// it equals the exact evaluator's answer to kModalTolerance of the largest entry, for the
// default loop, a stiff specimen and three tables.
TEST(FrequencyViews, TheModalFormOfAManyPointGridEqualsTheExactEvaluatorAtEveryPoint) {
  for (const std::vector<std::string>& sets : std::vector<std::vector<std::string>>{
           {}, {"specimen.natural_frequency_hz=30", "specimen.damping_ratio=0.01"}, {"array.tables=3"}}) {
    const ClosedLoop loop = build_closed_loop(testing::model_with(sets));
    const std::vector<double> f = log_frequencies(0.1, 200.0, 2000);
    const std::vector<Eigen::MatrixXcd> H = loop_frequency_response(loop, f);
    ASSERT_EQ(H.size(), f.size());
    double scale = 0.0, err = 0.0;
    for (std::size_t k = 0; k < f.size(); ++k) {
      const Eigen::MatrixXcd exact = loop.acceleration_frf(f[k]);
      scale = std::max(scale, exact.cwiseAbs().maxCoeff());
      err = std::max(err, (H[k] - exact).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(err, kModalTolerance * scale) << ::testing::PrintToString(sets);
    EXPECT_GT(err, 0.0) << "the modal form was not used";  // it is another computation
  }
}

}  // namespace
}  // namespace shakearray
