// FFC and RFC built from an identified model (compensator.model = a fit.toml) and the
// sensor-aware realization of the inverse (compensators/ffc.hpp): the analytic form against
// the state space, the goal in the digital loop, the time view against the frequency view,
// and the refusals of a bad model file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "shakearray/compensators/ffc.hpp"
#include "shakearray/compensators/rfc.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/experiments/runs/identify_run.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/identify/synthetic.hpp"
#include "temp_folder.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using cd = std::complex<double>;
using testing::jw;
using testing::model_with;
using testing::rel_err;

void write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

// Every flag combination: the state space of inverse_chain against realized_inverse.
TEST(SensorAwareInverse, StateSpaceEqualsItsTransferFunction) {
  const ModelParams m = model_with();
  for (const char* inverse : {"given_motion", "free_table"})
    for (const bool sensor : {false, true})
      for (const bool lag : {false, true}) {
        const InverseRealization how{inverse, 300.0, sensor, lag, hold_delay_s(1, 4096.0)};
        const StateSpace ss = inverse_chain(m.tables[0], how);
        EXPECT_EQ(ss.nx(), how.filter_order() + (std::string(inverse) == "free_table" ? 1 : 0));
        for (double f : {0.5, 9.0, 80.0, 700.0}) {
          const cd a = -frequency_response(ss, f)(0, 0), b = realized_inverse(m.tables[0], how, jw(f));
          EXPECT_LT(rel_err(a, b), 1e-9) << inverse << " sensor " << sensor << " lag " << lag << " at " << f << " Hz";
        }
      }
}

// The adaptive FFC's split, (a s + b) H: a y_1 + b y_2 of inverse_basis is the realized
// given_motion inverse, for every flag combination.
TEST(SensorAwareInverse, BasisTimesAAndBIsTheRealizedInverse) {
  const TableParams t = model_with().tables[0];
  for (const bool sensor : {false, true})
    for (const bool lag : {false, true}) {
      const InverseRealization how{"given_motion", 300.0, sensor, lag, hold_delay_s(0, 4096.0)};
      const StateSpace basis = inverse_basis(t, how);
      ASSERT_EQ(basis.ny(), 2);
      EXPECT_EQ(basis.nx(), how.filter_order());
      for (double f : {0.5, 9.0, 80.0, 700.0}) {
        const Eigen::MatrixXcd y = frequency_response(basis, f);
        const cd got = inverse_a(t) * y(0, 0) + inverse_b(t) * y(1, 0);
        EXPECT_LT(rel_err(got, realized_inverse(t, how, jw(f))), 1e-9) << sensor << lag << " at " << f << " Hz";
      }
    }
}

// With the sensors and the hold in front of it, the sensor-aware inverse is the ideal one to
// second order in w: realized x G_sen x e^{-s tau_hold} / C = 1 + O((n w / w_c)^2).
TEST(SensorAwareInverse, CancelsSensorsHoldAndLowPassToSecondOrder) {
  const TableParams t = model_with().tables[0];
  const double fs = 4096.0, fc = 300.0;
  const InverseRealization how{"given_motion", fc, true, true, hold_delay_s(0, fs)};
  const double ws = 2.0 * std::numbers::pi * t.sensor.natural_frequency_hz, zs = t.sensor.damping_ratio;
  for (double f : {1.0, 3.0, 9.0}) {
    const cd s = jw(f);
    const cd sensor = ws * ws / (s * s + 2.0 * zs * ws * s + ws * ws);
    const cd ratio = realized_inverse(t, how, s) * sensor * std::exp(-s * how.hold_delay_s) / ffc_inverse(t, "given_motion", s);
    const double x = how.filter_order() * f / fc;
    EXPECT_LT(std::abs(ratio - 1.0), 0.6 * x * x + 1e-6) << f << " Hz";  // (n f / f_c)^2 / 2, and a margin
    EXPECT_LT(std::abs(std::arg(ratio)), 0.5 * x * x * x + 1e-6) << f << " Hz";
  }
  // The plain realization leaves the sensors' and the low pass's lag: about 0.17 rad at 9 Hz.
  const InverseRealization plain{"given_motion", fc, false, false, 0.0};
  const cd s = jw(9.0);
  const cd sensor = ws * ws / (s * s + 2.0 * zs * ws * s + ws * ws);
  EXPECT_GT(std::abs(std::arg(realized_inverse(t, plain, s) * sensor / ffc_inverse(t, "given_motion", s))), 0.15);
}

class FitBuilt : public TempFolderTest {
 protected:
  FitBuilt() : TempFolderTest("fit_built") {}
  // The hydraulic fit of a synthetic record of the configured bare table, with the
  // sensors, written as `shakearray identify` writes it.
  std::filesystem::path fit_toml() {
    const Config base;
    identify::HydraulicSpec spec;
    spec.common.input = "drive";
    spec.common.outputs = {"acceleration", "delta_p"};
    spec.start = identify::perturbed_table(identify::synthetic_table_truth(base), true);
    spec.fit.insert(spec.fit.end(), {"sensor_hz", "sensor_zeta"});
    IdentifyRun run;
    identify::SyntheticTable st;
    st.duration_s = 10.0;
    run.record = identify::synthetic_table_record(base, st);
    run.fit = identify::fit_hydraulic(run.record, spec);
    EXPECT_TRUE(run.fit.solve.converged);
    const auto path = dir_ / "fit.toml";
    write(path, fit_toml_text = shakearray::fit_toml(run));
    return path;
  }
  std::string fit_toml_text;
};

Config fit_built_config(const std::filesystem::path& fit) {
  Config c;
  for (const std::string s : {"compensator.name=ffc", "compensator.sensor_inverse=true",
                              "compensator.lag_compensation=true"})
    c.set(s);
  c.set("compensator.model=\"" + fit.string() + "\"");
  return c;
}

// The goal: H12 at f_p <= -20 dB in the digital loop at 4096 Hz with the Table 1
// sensors, and H11 within 3 dB around f_p; the plain realization does not reach it.
TEST_F(FitBuilt, ReachesMinus20dBAtTheSpecimenFrequencyInTheDigitalLoop) {
  const Config c = fit_built_config(fit_toml());
  const ModelParams m = c.model();
  const double fs = c.simulation_options().sample_rate_hz, fp = m.lumped->natural_frequency_hz;
  ASSERT_EQ(fs, 4096.0);
  ASSERT_EQ(m.tables[0].sensor.natural_frequency_hz, 150.0);  // the plant keeps the Table 1 sensors
  const Simulator fit(m, c.simulation_options(), make_compensator(c, m, fs));
  fit.require_digital_stable();
  EXPECT_LT(db(fit.digital_frf(fp)(1, 0)), -20.0);
  for (double f = 0.5 * fp; f <= 2.0 * fp; f += 0.05) EXPECT_LT(std::abs(db(fit.digital_frf(f)(0, 0))), 3.0) << f;

  Config plain;
  plain.set("compensator.name=ffc");
  const Simulator p(m, plain.simulation_options(), make_compensator(plain, m, fs));
  EXPECT_GT(db(p.digital_frf(fp)(1, 0)), -10.0);
}

// compensator.model changes the compensator's model, not the plant: the realization equals
// FFC built on the configuration with the fit's values set, and differs from the nominal.
TEST_F(FitBuilt, ModelFileGivesTheCompensatorsModelOnly) {
  const auto path = fit_toml();
  const Config c = fit_built_config(path);
  const ModelParams plant = c.model();
  EXPECT_EQ(plant.tables[0].bulk_modulus_pa, Config().model().tables[0].bulk_modulus_pa);
  const auto comp = make_compensator(c, plant, 4096.0);
  Config overlaid = c;
  overlaid.merge_model_text(fit_toml_text, "fit");
  FfcParams p;
  p.sensor_inverse = p.lag_compensation = true;
  const StateSpace want = ffc_realization(overlaid.model(), p, 0, 4096.0);
  const StateSpace nominal = ffc_realization(plant, p, 0, 4096.0);
  ASSERT_NE(comp->realization(), nullptr);
  for (double f : {2.0, 9.0, 40.0}) {
    const cd got = frequency_response(*comp->realization(), f)(0, 0);
    EXPECT_LT(rel_err(got, frequency_response(want, f)(0, 0)), 1e-12) << f;
    EXPECT_GT(rel_err(got, frequency_response(nominal, f)(0, 0)), 1e-6) << f;  // the fit is not the truth exactly
  }
}

// RFC takes the modal fit's [specimen] (and [table], [valve] for its inverse).
TEST_F(FitBuilt, RfcTakesTheSpecimenOfAModelFile) {
  write(dir_ / "spec.toml", "[specimen]\nnatural_frequency_hz = 8.1\ndamping_ratio = 0.04\n");
  Config c;
  c.set("compensator.name=rfc");
  c.set("compensator.model=\"" + (dir_ / "spec.toml").string() + "\"");
  const auto comp = make_compensator(c, c.model(), 4096.0);
  Config want_c;
  want_c.set("specimen.natural_frequency_hz=8.1");
  want_c.set("specimen.damping_ratio=0.04");
  const StateSpace want = rfc_realization(want_c.model(), RfcParams{});
  for (double f : {3.0, 8.1, 20.0})
    EXPECT_LT(rel_err(frequency_response(*comp->realization(), f)(0, 0), frequency_response(want, f)(0, 0)), 1e-12);
}

TEST_F(FitBuilt, BadModelFilesAreRefusedNamingWhatIsWrong) {
  const auto refusal = [&](const std::string& text) {
    write(dir_ / "m.toml", text);
    Config c;
    c.set("compensator.name=ffc");
    c.set("compensator.model=\"" + (dir_ / "m.toml").string() + "\"");
    try {
      (void)make_compensator(c, c.model(), 4096.0);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal("[simulate]\nseed = 3\n").find("'simulate.seed' is not a model key"), std::string::npos);
  EXPECT_NE(refusal("# only comments\n").find("sets no model key"), std::string::npos);
  EXPECT_NE(refusal("[table]\nbulk_modulus_pa = -1.0\n").find("table.bulk_modulus_pa"), std::string::npos);
  EXPECT_NE(refusal("[table\n").find("malformed TOML"), std::string::npos);
  Config c;
  c.set("compensator.name=ffc");
  c.set("compensator.model=\"" + (dir_ / "missing.toml").string() + "\"");
  try {
    (void)make_compensator(c, c.model(), 4096.0);
    ADD_FAILURE() << "a missing model file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("compensator.model: model file '", 0), 0u) << e.what();
  }
}

// Both views of the fit-built loop: the H1 estimate from a time-view noise run equals the
// digital loop's frequency view.
TEST_F(FitBuilt, TimeViewAgreesWithTheDigitalFrequencyView) {
  Config c = fit_built_config(fit_toml());
  // The noise run takes table 2's delta-P to the supply pressure (the linear model has no
  // bound there): the fallback would rightly switch FFC off; this compares the two views.
  c.set("safety.fallback=false");
  const ModelParams m = c.model();
  const SimulationOptions o = c.simulation_options();
  FrfMeasurementOptions how;
  how.duration_s = 136.0;  // 0.0625 Hz bins: the specimen peak at 9 Hz is 0.54 Hz wide
  how.discard_s = 8.0;
  how.segment_length = 65536;
  const MeasuredFrf h1 = measure_frf(m, o, make_compensator(c, m, o.sample_rate_hz), how);
  ASSERT_EQ(h1.outputs.size(), 2u);
  const Simulator sim(m, o, make_compensator(c, m, o.sample_rate_hz));
  for (double f : {2.0, 5.0, 9.0, 20.0}) {
    const auto b = static_cast<std::size_t>(std::llround(f / h1.outputs[0].f_hz[1]));
    const double fb = h1.outputs[0].f_hz[b];
    const Eigen::MatrixXcd H = sim.digital_frf(fb);
    EXPECT_NEAR(db(h1.outputs[0].h[b]), db(H(0, 0)), 0.1) << fb;
    EXPECT_NEAR(db(h1.outputs[1].h[b]), db(H(1, 0)), 0.5) << fb;
  }
}

}  // namespace
}  // namespace shakearray
