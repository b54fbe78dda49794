// Tables given as linear models (core/lti_table.hpp): each view against an answer computed
// here independently, in complex arithmetic from the published or configured blocks.
#include <gtest/gtest.h>

#include <fstream>
#include <matio.h>

#include "shakearray/core/config.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/plant.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "temp_folder.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using cd = std::complex<double>;
using testing::jw;
using testing::rel_err;
constexpr double kPi = std::numbers::pi;

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

Config config_with(const std::vector<std::string>& sets) {
  Config c;
  for (const auto& s : sets) c.set(s);
  return c;
}

// The model of these assignments is refused in one line holding `words`.
void refused(const std::vector<std::string>& sets, const std::string& words) {
  try {
    (void)config_with(sets).model();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return;
  }
  ADD_FAILURE() << "accepted: " << words;
}

// A 20 Hz, zeta 0.6 table with a 35 Hz real pole and a 4.3 ms delay, bare.
const std::vector<std::string> kTransfer = {
    "table.model=transfer", "table.transfer.gain=0.98", "table.transfer.pole_pairs=[[20.0, 0.6]]",
    "table.transfer.real_poles_hz=[35.0]", "specimen.model=none"};

cd transfer_g(double f) {
  const cd s = jw(f);
  const double w1 = 2 * kPi * 20.0, w2 = 2 * kPi * 35.0;
  return 0.98 * w1 * w1 / (s * s + 2.0 * 0.6 * w1 * s + w1 * w1) * w2 / (s + w2);
}

TEST(TableModels, ATransferTableIsItsTransferFunctionInTheContinuousView) {
  const ClosedLoop loop = build_closed_loop(config_with(kTransfer).model());
  ASSERT_TRUE(loop.stable());
  for (double f : {0.3, 2.0, 15.0, 60.0, 300.0}) {
    SCOPED_TRACE(f);
    // command = d_r = a_r / s^2, acceleration = s^2 x: H = G.
    EXPECT_LT(rel_err(loop.acceleration_frf(f)(0, 0), transfer_g(f)), 1e-9);
    EXPECT_LT(std::abs(loop.acceleration_frf(f)(1, 0)), 1e-12);
  }
}

TEST(TableModels, TheContinuousDelayIsPadeAndCloseToTheExactDelayBelowOmegaTauOfTheOrder) {
  auto sets = kTransfer;
  sets.push_back("table.delay_s=0.0043");
  const ClosedLoop loop = build_closed_loop(config_with(sets).model());
  const TransferFunction pade = pade_delay(0.0043, 6);
  for (double f : {1.0, 10.0, 50.0, 150.0}) {
    SCOPED_TRACE(f);
    const cd h = loop.acceleration_frf(f)(0, 0);
    EXPECT_LT(rel_err(h, transfer_g(f) * pade.at(jw(f))), 1e-9);
    // omega tau <= 4: the (6, 6) approximant's phase within a hundredth of a degree
    const cd exact = transfer_g(f) * std::exp(-jw(f) * 0.0043);
    EXPECT_NEAR(std::arg(h / exact) * 180.0 / kPi, 0.0, 0.01);
  }
}

TEST(TableModels, TheDigitalLoopDelaysTheCommandExactlyByWholeTicksAndWithinATick) {
  // Whole ticks: the displacement is the undelayed run's, shifted by 3 ticks.
  const double fs = 4096.0;
  SimulationOptions o;
  o.sample_rate_hz = fs;
  const std::size_t n = 4096;
  const Reference ref = testing::sine_reference(7.0, fs, n, 2.0);
  auto run = [&](const std::vector<std::string>& extra, const SimulationOptions& opt, const Reference& r) {
    auto sets = kTransfer;
    sets.insert(sets.end(), extra.begin(), extra.end());
    Simulator sim(config_with(sets).model(), opt);
    TimeHistory log;
    const Reference refs[1] = {r};
    EXPECT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
    return log;
  };
  const TimeHistory a = run({}, o, ref), b = run({"table.delay_s=" + num(3.0 / fs)}, o, ref);
  const auto& xa = a.channel("table1.displacement_m");
  const auto& xb = b.channel("table1.displacement_m");
  const auto& aa = a.channel("table1.acceleration_m_s2");
  const auto& ab = b.channel("table1.acceleration_m_s2");
  double worst = 0.0, worst_a = 0.0, scale = 0.0, scale_a = 0.0;
  for (std::size_t k = 3; k < n; ++k) {
    worst = std::max(worst, std::abs(xb[k] - xa[k - 3]));
    worst_a = std::max(worst_a, std::abs(ab[k] - aa[k - 3]));
    scale = std::max(scale, std::abs(xa[k]));
    scale_a = std::max(scale_a, std::abs(aa[k]));
  }
  EXPECT_LT(worst, 1e-12 * scale);
  EXPECT_LT(worst_a, 1e-10 * scale_a);

  // Half a tick at fs is one whole tick at 2 fs with every command held for two ticks.
  Reference slow = ref, fast;
  fast.fs_hz = 2.0 * fs;
  for (std::size_t k = 0; k < n; ++k)
    for (int r = 0; r < 2; ++r) {
      fast.acceleration_m_s2.push_back(slow.acceleration_m_s2[k]);
      fast.velocity_m_s.push_back(slow.velocity_m_s[k]);
      fast.displacement_m.push_back(slow.displacement_m[k]);
    }
  SimulationOptions of = o;
  of.sample_rate_hz = 2.0 * fs;
  const TimeHistory h = run({"table.delay_s=" + num(0.5 / fs)}, o, slow);
  const TimeHistory g = run({"table.delay_s=" + num(1.0 / (2.0 * fs))}, of, fast);
  const auto& xh = h.channel("table1.displacement_m");
  const auto& xg = g.channel("table1.displacement_m");
  worst = 0.0;
  for (std::size_t k = 0; k < n; ++k) worst = std::max(worst, std::abs(xh[k] - xg[2 * k]));
  EXPECT_LT(worst, 1e-11 * scale);
}

TEST(TableModels, TheDigitalFrequencyViewMatchesSinesInTheTimeViewWithAFractionalDelay) {
  auto sets = kTransfer;
  sets.push_back("table.delay_s=0.0043");
  SimulationOptions o;
  Simulator sim(config_with(sets).model(), o);
  sim.require_digital_stable();
  for (double f : {2.0, 12.0, 40.0}) {
    const auto n = static_cast<std::size_t>(o.sample_rate_hz * 12.0);
    const Reference refs[1] = {testing::sine_reference(f, o.sample_rate_hz, n)};
    TimeHistory log;
    ASSERT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
    const auto& y = log.channel("table1.acceleration_m_s2");
    const double w = 2 * kPi * f;
    const auto m = static_cast<std::size_t>(std::llround(std::floor(4.0 * f) * o.sample_rate_hz / f));
    double s = 0, c = 0;
    for (std::size_t k = n - m; k < n; ++k) {
      const double t = static_cast<double>(k) / o.sample_rate_hz;
      s += y[k] * std::sin(w * t);
      c += y[k] * std::cos(w * t);
    }
    const cd h(2.0 * s / static_cast<double>(m), 2.0 * c / static_cast<double>(m));
    SCOPED_TRACE(f);
    EXPECT_LT(rel_err(h, sim.digital_frf(f)(0, 0)), 2e-3);
    // and the digital view is the exact delay's, to the hold's half tick and the sampling
    const cd exact = transfer_g(f) * std::exp(-jw(f) * 0.0043);
    EXPECT_NEAR(std::abs(sim.digital_frf(f)(0, 0)) / std::abs(exact), 1.0, 0.01);
  }
}

TEST(TableModels, ACompliantTableMovesWithItsSpecimensForceAsTheCoupledEquationsSay) {
  // Two transfer tables, compliance 1 / (m_a s^2 + c_a s + k_a), the paper's lumped specimen.
  const double ma = 6000.0, ca = 2.0e5, ka = 4.0e7;
  Config c = config_with({"table.model=transfer", "table.transfer.gain=1.0", "table.transfer.pole_pairs=[[25.0, 0.7]]",
                          "table.compliance.num=[1.0]",
                          "table.compliance.den=[" + num(ma) + ", " + num(ca) + ", " +
                              num(ka) + "]"});
  const ModelParams p = c.model();
  const ClosedLoop loop = build_closed_loop(p);
  ASSERT_TRUE(loop.stable());
  const double k = p.lumped->stiffness_n_per_m(), cs = p.lumped->damping_n_s_per_m(), M = p.lumped->mass_kg;
  for (double f : {1.0, 6.0, 9.0, 14.0, 40.0}) {
    const cd s = jw(f);
    const double w = 2 * kPi * 25.0;
    const cd G = w * w / (s * s + 1.4 * w * s + w * w), Gc = 1.0 / (ma * s * s + ca * s + ka), z = k + cs * s;
    // Command d_1 = 1 / s^2 (unit reference acceleration on table 1), d_2 = 0. Unknowns x1, x2, q:
    //   x_i = G d_i + Gc z (q - x_i),  M s^2 q = z (x1 - q) + z (x2 - q)
    Eigen::Matrix3cd A;
    A << 1.0 + Gc * z, 0.0, -Gc * z, 0.0, 1.0 + Gc * z, -Gc * z, -z, -z, M * s * s + 2.0 * z;
    const Eigen::Vector3cd rhs(G / (s * s), 0.0, 0.0);
    const Eigen::Vector3cd x = A.partialPivLu().solve(rhs);
    const Eigen::MatrixXcd H = loop.acceleration_frf(f);
    SCOPED_TRACE(f);
    EXPECT_LT(rel_err(H(0, 0), s * s * x(0)), 1e-8);
    EXPECT_LT(rel_err(H(1, 0), s * s * x(1)), 1e-8);
  }
}

TEST(TableModels, TheVrthsTransferSystemIsThePublishedClosedLoop) {
  Config c;
  c.merge_file(std::string(SHAKEARRAY_SOURCE_DIR) + "/configs/vrths_transfer_system.toml");
  const ClosedLoop loop = build_closed_loop(c.model());
  ASSERT_TRUE(loop.stable());
  // The blocks of Silva et al. (2020), evaluated at s as complex numbers.
  const double a1b0 = 2.1283e13, a2 = 4.2297e6, a3 = 3.3, b1 = 425.0, b2 = 9.9976e4;
  const double me = 29.13, ke = 1.19e6, ce = 2.0 * 0.0097 * me * std::sqrt(ke / me);
  for (double f : {0.2, 1.0, 5.0, 20.0, 60.0, 200.0}) {
    const cd s = jw(f);
    const cd Gs = a1b0 / (s * s + b1 * s + b2), Ga = 1.0 / (s + a3), Ge = 1.0 / (me * s * s + ce * s + ke);
    const cd G0 = Ga * Ge / (1.0 + Ga * Ge * a2 * s);
    const cd Gp = 1.0261 * Gs * G0 / (1.0 + Gs * G0);
    const cd Gc = 2.0 + 95.0 / s, Gt = 50.8 * (s + 168.6) / (s + 8570.0);
    const cd loop_h = Gt * Gc * Gp / (1.0 + Gc * Gp);
    SCOPED_TRACE(f);
    EXPECT_LT(rel_err(loop.acceleration_frf(f)(0, 0), loop_h), 1e-8);
  }
}

// The maRTHS benchmark's plant as the benchmark's code writes it: zpk(z, p, k), roots in Hz
// times 2 pi, evaluated here as products of (s - root).
cd zpk(cd s, double k, const std::vector<cd>& z, const std::vector<cd>& p) {
  cd h = k;
  for (const cd& r : z) h *= s - 2.0 * kPi * r;
  for (const cd& r : p) h /= s - 2.0 * kPi * r;
  return h;
}

Eigen::Matrix2cd marths_published(double f) {
  const cd s = jw(f), fa(-50.0, -63.0), fb(-50.0, 63.0);
  Eigen::Matrix2cd H;
  H(0, 0) = zpk(s, 2165.2, {-120.0, -90.0}, {-2.65, -40.0, fa, fb});
  H(1, 0) = zpk(s, 349.95, {-120.0, -90.0}, {-2.65, -40.0, fa, fb});
  H(0, 1) = zpk(s, 4.5394e6, {-3.0}, {-3.5, -18.5, fa, fb});
  H(1, 1) = zpk(s, 1.9238e7, {-5.0}, {-3.5, -18.5, fa, fb});
  return H;
}

TEST(TableModels, MarthsPlantIsThePublishedZpk) {
  Config c;
  c.merge_file(std::string(SHAKEARRAY_SOURCE_DIR) + "/configs/marths_plant.toml");
  const ModelParams p = c.model();
  ASSERT_TRUE(p.lti);
  // Each column's two entries share their poles: one set of 4 states per column.
  EXPECT_EQ(p.lti->sys.nx(), 8);
  const ClosedLoop loop = build_closed_loop(p);
  ASSERT_TRUE(loop.stable());
  for (double f : {0.01, 0.5, 2.65, 10.0, 40.0, 80.0, 100.0, 400.0}) {
    const Eigen::Matrix2cd want = marths_published(f);
    const Eigen::MatrixXcd got = loop.acceleration_frf(f);
    SCOPED_TRACE(f);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) EXPECT_LT(rel_err(got(i, j), want(i, j)), 1e-9) << "H" << i + 1 << j + 1;
  }
  // The time view (what simulate runs, at the benchmark's 1024 Hz): a sine command on one
  // actuator moves both as the published column does, behind the hold's half tick.
  const SimulationOptions o = c.simulation_options();
  ASSERT_EQ(o.sample_rate_hz, 1024.0);
  Simulator sim(p, o);
  sim.require_digital_stable();
  for (double f : {1.0, 5.0, 20.0}) {
    for (int j = 0; j < 2; ++j) {
      const auto n = static_cast<std::size_t>(o.sample_rate_hz * 8.0);
      const Reference refs[2] = {j == 0 ? testing::sine_reference(f, o.sample_rate_hz, n, 0.1)
                                        : testing::at_rest(o.sample_rate_hz, n),
                                 j == 1 ? testing::sine_reference(f, o.sample_rate_hz, n, 0.1)
                                        : testing::at_rest(o.sample_rate_hz, n)};
      TimeHistory log;
      ASSERT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
      const double w = 2 * kPi * f;
      const auto m = static_cast<std::size_t>(std::llround(std::floor(2.0 * f) * o.sample_rate_hz / f));
      const cd d_r = -0.1 / (w * w);  // the command's amplitude, a sine
      for (int i = 0; i < 2; ++i) {
        const auto& x = log.channel("table" + std::to_string(i + 1) + ".displacement_m");
        double sn = 0, cs = 0;
        for (std::size_t k = n - m; k < n; ++k) {
          const double t = static_cast<double>(k) / o.sample_rate_hz;
          sn += x[k] * std::sin(w * t);
          cs += x[k] * std::cos(w * t);
        }
        const cd h = cd(2.0 * sn / static_cast<double>(m), 2.0 * cs / static_cast<double>(m)) / d_r;
        const cd want = marths_published(f)(i, j) * std::exp(-jw(f) * 0.5 / o.sample_rate_hz);
        SCOPED_TRACE("f " + num(f) + " H" + std::to_string(i + 1) + std::to_string(j + 1));
        EXPECT_LT(rel_err(h, want), 2e-3);
      }
    }
  }
}

TEST(TableModels, ATransferMatrixIsRefusedNamingTheEntry) {
  const std::vector<std::string> two = {"array.tables=2", "table.model=transfer_matrix", "specimen.model=none",
                                        "table.h1_1.pole_pairs=[[20.0, 0.5]]"};
  refused(two, "[table.h2_2] is missing");
  auto bad = two;
  bad.push_back("table.h2_2.num=[1.0]");
  bad.push_back("table.h2_2.den=[1.0, -2.0, 100.0]");
  refused(bad, "table.h2_2");
  bad = two;
  bad.push_back("table.h3_1.pole_pairs=[[20.0, 0.5]]");
  refused(bad, "'table.h3_1.pole_pairs' (--set) names an entry beyond array.tables = 2");
  bad = two;
  bad.push_back("table.h2_2.pole_pairs=[[20.0, 0.5]]");
  bad.push_back("table.h1_2.poles=[1.0]");
  refused(bad, "unknown config key 'table.h1_2.poles'");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.5]]", "table.h1_1.gain=1.0"},
          "(an entry of a transfer_matrix)");
  // An entry that needs no table beyond the array is fine, and an absent off-diagonal entry
  // is no path: two independent tables.
  auto ok = two;
  ok.push_back("table.h2_2.pole_pairs=[[30.0, 0.5]]");
  const ClosedLoop loop = build_closed_loop(config_with(ok).model());
  EXPECT_LT(std::abs(loop.acceleration_frf(5.0)(1, 0)), 1e-14);
  EXPECT_GT(std::abs(loop.acceleration_frf(5.0)(1, 1)), 0.5);
}

class TableModelFiles : public TempFolderTest {
 protected:
  TableModelFiles() : TempFolderTest("table_models") {}
};

TEST_F(TableModelFiles, AnExportedStateSpaceComesBackWithTheSameFrequencyResponse) {
  const ModelParams p = Config{}.model();
  const ClosedLoop loop = build_closed_loop(p);
  const std::filesystem::path file = dir_ / "loop.json";
  std::ofstream(file) << state_space_json(loop).dump();
  Config c = config_with({"table.model=state_space", "table.state_space.command=acceleration", "specimen.model=none"});
  c.set("table.state_space.file=\"" + file.string() + "\"");
  const ClosedLoop back = build_closed_loop(c.model());
  ASSERT_TRUE(back.stable()) << "the generator's integrators are the model's own";
  for (double f : {0.1, 1.0, 8.0, 9.3, 30.0, 150.0}) {
    const Eigen::MatrixXcd a = loop.acceleration_frf(f), b = back.acceleration_frf(f);
    SCOPED_TRACE(f);
    EXPECT_LT((a - b).norm() / a.norm(), 1e-10);
  }
}

TEST_F(TableModelFiles, AStateSpaceFileThatIsAFolderOrNotJsonIsRefusedNamingIt) {
  const auto refused = [&](const std::string& file, const std::string& words) {
    Config c = config_with({"table.model=state_space", "specimen.model=none"});
    c.set("table.state_space.file=\"" + file + "\"");
    try {
      (void)c.model();
      ADD_FAILURE() << "accepted " << file;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  refused(dir_.string(), "is not a regular file");
  refused((dir_ / "missing.json").string(), "does not exist");
  std::ofstream(dir_ / "bad.json") << "{\"A\": [[1, 2], [3]]}";
  refused((dir_ / "bad.json").string(), "matrix 'A' is not rectangular");
}

TEST_F(TableModelFiles, AStateSpaceFromAMatFileIsTheSameTable) {
  // The 20 Hz, zeta 0.6 pair as variables A, B, C of a v7.3 .mat (D left out: zero).
  const double w = 2 * kPi * 20.0;
  const Eigen::Matrix2d A = (Eigen::Matrix2d() << 0.0, 1.0, -w * w, -1.2 * w).finished();
  const Eigen::Vector2d B(0.0, w * w);
  const Eigen::RowVector2d C(1.0, 0.0);
  const std::filesystem::path file = dir_ / "plant.mat";
  mat_t* mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT73);
  ASSERT_NE(mat, nullptr);
  const auto put = [&](const char* name, const Eigen::MatrixXd& m) {
    std::size_t dims[2] = {static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols())};
    Eigen::MatrixXd copy = m;  // column-major, as MATLAB stores it
    matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0);
    ASSERT_NE(v, nullptr);
    Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  };
  put("A", A);
  put("B", B);
  put("C", C);
  Mat_Close(mat);
  Config c = config_with({"array.tables=1", "table.model=state_space", "specimen.model=none"});
  c.set("table.state_space.file=\"" + file.string() + "\"");
  const ClosedLoop loop = build_closed_loop(c.model());
  for (double f : {1.0, 20.0, 90.0}) {
    const cd s = jw(f);
    EXPECT_LT(rel_err(loop.acceleration_frf(f)(0, 0), w * w / (s * s + 1.2 * w * s + w * w)), 1e-9);
  }
  // B of three rows for a 2 x 2 A: refused naming the sizes.
  mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT73);
  put("A", A);
  put("B", Eigen::Vector3d(0.0, 1.0, 2.0));
  put("C", C);
  Mat_Close(mat);
  try {
    (void)c.model();
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("the sizes disagree: A is 2x2, B 3x1"), std::string::npos) << e.what();
  }
}

TEST(TableModels, AStateSpaceInTomlArraysIsATable) {
  // x'' = -w^2 x - 2 z w x' + w^2 u as A, B, C: the 20 Hz, zeta 0.6 pair.
  const double w = 2 * kPi * 20.0;
  Config c = config_with({"array.tables=1", "table.model=state_space", "specimen.model=none"});
  c.set("table.state_space.A=[[0.0, 1.0], [" + num(-w * w) + ", " + num(-1.2 * w) + "]]");
  c.set("table.state_space.B=[[0.0], [" + num(w * w) + "]]");
  c.set("table.state_space.C=[[1.0, 0.0]]");
  const ClosedLoop loop = build_closed_loop(c.model());
  for (double f : {1.0, 20.0, 90.0}) {
    const cd s = jw(f);
    EXPECT_LT(rel_err(loop.acceleration_frf(f)(0, 0), w * w / (s * s + 1.2 * w * s + w * w)), 1e-9);
  }
}

TEST(TableModels, BadModelsAreRefusedNamingTheKeyAndTheValue) {
  refused({"table.model=transfer", "table.transfer.num=[1.0]", "table.transfer.den=[1.0, -2.0, 100.0]"},
          "not in the left half-plane");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, -0.1]]"}, "table.transfer.pole_pairs");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.5]]", "table.transfer.real_zeros_hz=[1.0, 2.0, 3.0]"},
          "more zeros (3) than poles (2)");
  refused({"table.model=transfer", "table.transfer.num=[1.0, 2.0, 3.0]", "table.transfer.den=[1.0, 2.0]"},
          "more zeros");
  refused({"table.model=transfer", "table.transfer.real_poles_hz=[10.0]"}, "at least 2 more poles than zeros");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.5]]", "table.delay_s=-0.001"},
          "'table.delay_s' = -0.001");
  refused({"array.tables=1", "table.model=state_space", "table.state_space.A=[[0.0, 1.0], [-1.0, -1.0]]",
           "table.state_space.B=[[0.0], [1.0], [2.0]]", "table.state_space.C=[[1.0, 0.0]]"},
          "the sizes disagree: A is 2x2, B 3x1");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.5]]", "valve.natural_frequency_hz=80.0"},
          "valve.natural_frequency_hz");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.5]]", "table.plant.a2=1.0"},
          "does not use [table.plant]");
  refused({"table.model=transfer", "table.transfer.pole_pairs=[[20.0, 0.5]]", "table.transfer.poles=[1.0]"},
          "unknown config key 'table.transfer.poles'");
  refused({"table.model=wobbly"}, "table.model");
}

TEST(TableModels, TheHydraulicDefaultIsUntouched) {
  // The default is hydraulic under TVC; its plant and loop do not change with the new keys.
  const ModelParams p = Config{}.model();
  EXPECT_FALSE(p.lti.has_value());
  EXPECT_EQ(p.control_gains(), p.tvc);
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

TEST(TableModels, ACompensatorThatNeedsTheHydraulicModelIsRefusedOnABlackBox) {
  auto sets = kTransfer;
  sets.push_back("table.delay_s=0.0043");
  sets.push_back("compensator.name=ffc");
  Config c = config_with(sets);
  const ModelParams p = c.model();
  try {
    (void)make_compensator(c, p, 4096.0);
    ADD_FAILURE() << "ffc accepted on a transfer table";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("needs the hydraulic table model"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("table.model = \"transfer\""), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

// The synthetic 3-storey shear specimen (identify/synthetic.hpp) as matrices and as its modes.
struct ShearBuilding {
  Eigen::Vector3d m{2000.0, 2000.0, 1500.0}, k{8.0e6, 6.0e6, 4.0e6}, zeta{0.02, 0.03, 0.04};
  Eigen::Matrix3d M, K, C, Phi;  // Phi mass-normalized, columns by frequency
  Eigen::Vector3d w, L;
  ShearBuilding() {
    M = m.asDiagonal();
    K << k(0) + k(1), -k(1), 0.0, -k(1), k(1) + k(2), -k(2), 0.0, -k(2), k(2);
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix3d> es(K, M);
    w = es.eigenvalues().cwiseSqrt();
    Phi = es.eigenvectors();
    for (int j = 0; j < 3; ++j) Phi.col(j) /= std::sqrt(Phi.col(j).dot(M * Phi.col(j)));
    L = Phi.transpose() * M * Eigen::Vector3d::Ones();
    const Eigen::Vector3d c = (2.0 * zeta.array() * w.array()).matrix();
    C = M * Phi * c.asDiagonal() * Phi.transpose() * M;
  }
  static std::string row(const Eigen::RowVectorXd& r) {
    std::string s = "[";
    for (Eigen::Index j = 0; j < r.size(); ++j) s += (j ? ", " : "") + num(r(j));
    return s + "]";
  }
  static std::string rows(const Eigen::MatrixXd& a) {
    std::string s = "[";
    for (Eigen::Index i = 0; i < a.rows(); ++i) s += (i ? ", " : "") + row(a.row(i));
    return s + "]";
  }
  // [q1 q2 q3 x_b]: forces from the relative motion q - x_b.
  static Eigen::Matrix4d full(const Eigen::Matrix3d& a) {
    Eigen::Matrix4d f;
    const Eigen::Vector3d a1 = a * Eigen::Vector3d::Ones();
    f << a, -a1, -a1.transpose(), a1.sum();
    return f;
  }
  std::vector<std::string> as_matrices() const {
    return {"specimen.model=matrices", "specimen.dofs=[\"floor1\", \"floor2\", \"floor3\"]",
            "specimen.attachments=[\"table1\"]", "specimen.mass_matrix_kg=" + rows(M),
            "specimen.stiffness_matrix_n_per_m=" + rows(full(K)), "specimen.damping_matrix_n_s_per_m=" + rows(full(C))};
  }
  std::vector<std::string> as_modes(int modes) const {
    Eigen::Vector3d f = w / (2.0 * kPi);
    Eigen::VectorXd meff = L.cwiseProduct(L).head(modes);
    Eigen::MatrixXd r(3, modes);
    for (int j = 0; j < modes; ++j) r.col(j) = Phi.col(j) * L(j);
    return {"specimen.model=modal", "specimen.total_mass_kg=" + num(m.sum()),
            "specimen.modal_frequencies_hz=" + row(f.head(modes).transpose()),
            "specimen.modal_damping_ratios=" + row(zeta.head(modes).transpose()),
            "specimen.modal_masses_kg=" + row(meff.transpose()), "specimen.outputs=[\"floor1\", \"floor2\", \"floor3\"]",
            "specimen.modal_residues=" + rows(r), "specimen.attached_to=[\"table1\"]"};
  }
};

TEST(ModalSpecimen, AllModesOnTheHydraulicTableAreTheStructureItselfAndTheFloorsMoveAsItsDofs) {
  const ShearBuilding b;
  auto base = std::vector<std::string>{"array.tables=1"};
  auto mats = base, modes = base;
  for (const auto& s : b.as_matrices()) mats.push_back(s);
  for (const auto& s : b.as_modes(3)) modes.push_back(s);
  const ModelParams pm = config_with(mats).model(), pq = config_with(modes).model();
  const StateSpace sm = plant_state_space(pm), sq = plant_state_space(pq);
  const ClosedLoop lm = build_closed_loop(pm), lq = build_closed_loop(pq);
  for (double f : {0.5, 3.0, 7.7, 12.0, 25.0, 80.0}) {
    SCOPED_TRACE(f);
    EXPECT_LT(rel_err(lq.acceleration_frf(f)(0, 0), lm.acceleration_frf(f)(0, 0)), 1e-8);
    // a floor's displacement per valve drive: the DOF of the matrices, the point of the modes
    const Eigen::MatrixXcd hm = frequency_response(sm, f), hq = frequency_response(sq, f);
    for (int j = 0; j < 3; ++j) {
      const std::string floor = "floor" + std::to_string(j + 1);
      EXPECT_LT(rel_err(hq(sq.output_index("specimen." + floor + ".displacement"), 0),
                        hm(sm.output_index("specimen." + floor + ".displacement"), 0)),
                1e-8);
    }
  }
  EXPECT_EQ(config_with(modes).model().specimen.boundary_mass_kg.size(), 1U);
  EXPECT_NEAR(pq.specimen.boundary_mass_kg[0], 0.0, 1e-9 * b.m.sum()) << "all modes carry the whole mass";
}

TEST(ModalSpecimen, TwoModesOfThreeLeaveTheRestAsARigidMassAndTheFloorsFollowTheModalFit) {
  const ShearBuilding b;
  auto sets = kTransfer;
  sets.push_back("array.tables=1");
  for (const auto& s : b.as_modes(2)) sets.push_back(s);
  const ModelParams p = config_with(sets).model();
  EXPECT_NEAR(p.specimen.boundary_mass_kg[0], b.L(2) * b.L(2), 1e-6);
  const StateSpace s = plant_state_space(p);
  const Eigen::Index a_table = s.output_index("table1.acceleration");
  for (double f : {1.0, 7.0, 15.0, 30.0}) {
    const cd jwf = jw(f);
    const Eigen::MatrixXcd h = frequency_response(s, f);
    for (int j = 0; j < 3; ++j) {
      // identify's modal model: a_j / a_b = 1 - sum_m r_jm s^2 / (s^2 + 2 zeta w s + w^2)
      cd want = 1.0;
      for (int m = 0; m < 2; ++m)
        want -= b.Phi(j, m) * b.L(m) * jwf * jwf /
                (jwf * jwf + 2.0 * b.zeta(m) * b.w(m) * jwf + b.w(m) * b.w(m));
      const cd got = h(s.output_index("specimen.floor" + std::to_string(j + 1) + ".acceleration"), 0) / h(a_table, 0);
      EXPECT_LT(rel_err(got, want), 1e-9);
    }
  }
  // The time view logs the floors.
  SimulationOptions o;
  Simulator sim(p, o);
  const Reference refs[1] = {testing::sine_reference(5.0, o.sample_rate_hz, 4096)};
  TimeHistory log;
  ASSERT_EQ(sim.run(refs, &log).status, RunStatus::kOk);
  EXPECT_GT(std::abs(log.channel("specimen.floor3.acceleration_m_s2").back()), 0.0);
}

TEST(ModalSpecimen, EffectiveMassesBeyondTheTotalAreRefused) {
  try {
    (void)config_with({"array.tables=1", "specimen.model=modal", "specimen.total_mass_kg=1000.0",
                       "specimen.modal_frequencies_hz=[2.0, 6.0]", "specimen.modal_damping_ratios=[0.02, 0.02]",
                       "specimen.modal_masses_kg=[800.0, 400.0]"})
        .model();
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sum to 1200 kg, more than specimen.total_mass_kg = 1000"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace shakearray
