// A kind added to the identification registry from outside the library (static_gain_kind.cpp:
// one file, one registration) runs through `identify` as the built-ins do: its options from
// [identify.static_gain], its fit, fit.json and its fit.toml fragment; the registry refuses
// what it cannot take, naming it.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "shakearray/experiments/runs/identify_run.hpp"
#include "static_gain_kind.hpp"
#include "temp_folder.hpp"

namespace shakearray {
namespace {

class IdentifyKindTest : public TempFolderTest {
 protected:
  IdentifyKindTest() : TempFolderTest("kind") {}
  static void SetUpTestSuite() {
    static const bool registered = (register_static_gain_kind(identify::kinds()), true);
    (void)registered;
  }
  // y = 2.5 u + 0.3 + noise (sigma 0.01), u seeded white noise of unit variance, 2000 samples at 100 Hz.
  Config record_config(const std::string& extra) const {
    std::mt19937_64 rng(20261221);
    std::normal_distribution<double> n01(0.0, 1.0);
    std::ofstream csv(dir_ / "gain.csv");
    csv << "time,u,y\n";
    csv.precision(17);
    for (int k = 0; k < 2000; ++k) {
      const double u = n01(rng);
      csv << k * 0.01 << "," << u << "," << 2.5 * u + 0.3 + 0.01 * n01(rng) << "\n";
    }
    csv.close();
    Config c;
    c.merge_text("[identify]\ndata = \"" + (dir_ / "gain.csv").string() +
                     "\"\nkind = \"static_gain\"\ninput = \"u\"\noutputs = [\"y\"]\n"
                     "[identify.channels.u]\nrole = \"drive\"\nunit = \"1\"\n"
                     "[identify.channels.y]\nrole = \"acceleration\"\nunit = \"m/s2\"\n"
                     "detrend = \"none\"\n" +  // the kind fits the offset itself
                     extra,
                 "test");
    return c;
  }
};

TEST_F(IdentifyKindTest, ARegisteredKindFitsItsOptionsAndWritesItsFragment) {
  const IdentifyRun run = run_identify(record_config("[identify.static_gain]\noffset = true\n"));
  ASSERT_EQ(run.fit.kind, "static_gain");
  ASSERT_EQ(run.fit.parameters.size(), 2u);
  const identify::FitParameter& gain = run.fit.parameters[0];
  const identify::FitParameter& offset = run.fit.parameters[1];
  EXPECT_EQ(gain.name, "gain_y");
  // The least-squares answer of the data's truth (2.5, 0.3), within four standard errors;
  // the standard error itself near sigma / sqrt(N) = 2.2e-4.
  EXPECT_NEAR(gain.value, 2.5, 4.0 * gain.std);
  EXPECT_NEAR(offset.value, 0.3, 4.0 * offset.std);
  EXPECT_NEAR(gain.std, 0.01 / std::sqrt(2000.0), 0.3 * 0.01 / std::sqrt(2000.0));
  EXPECT_GT(run.fit.outputs.at(0).fit_percent, 99.0);
  const nlohmann::json j = fit_json(run);
  EXPECT_EQ(j["kind"], "static_gain");
  EXPECT_EQ(j["parameters"][0]["name"], "gain_y");
  const std::string toml = fit_toml(run);
  EXPECT_NE(toml.find("# gain_y = 2.49"), std::string::npos) << toml;
  // Without the offset, the gain alone (the offset is then in the residual).
  const IdentifyRun plain = run_identify(record_config(""));
  EXPECT_EQ(plain.fit.parameters.size(), 1u);
}

TEST_F(IdentifyKindTest, UnknownKindsOptionsAndDuplicatesAreRefusedNamingThem) {
  try {
    (void)run_identify(record_config("[identify.static_gain]\noffsett = true\n"));
    FAIL() << "a misspelt option of the kind was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no parameter 'offsett'"), std::string::npos) << e.what();
  }
  try {
    (void)run_identify(record_config("[identify.hydraulic]\nx = 1\n"));
    FAIL() << "another kind's sub-table was taken";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("[identify.hydraulic] is set but identify.kind = \"static_gain\""),
              std::string::npos)
        << e.what();
  }
  try {
    (void)run_identify(record_config("[identify.statc_gain]\noffset = true\n"));
    FAIL() << "a misspelt sub-table was taken";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("[identify.statc_gain] is neither [identify.channels.NAME]"), std::string::npos)
        << e.what();
  }
  Config typo = record_config("");
  typo.set("identify.kind=static_gian");
  try {
    (void)run_identify(typo);
    FAIL() << "an unknown kind was taken";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("static_gain"), std::string::npos) << m;
    EXPECT_NE(m.find("hydraulic"), std::string::npos) << m;
  }
  identify::KindRegistry r;
  register_static_gain_kind(r);
  EXPECT_THROW(register_static_gain_kind(r), std::invalid_argument);
  EXPECT_EQ(r.names(), std::vector<std::string>{"static_gain"});
}

}  // namespace
}  // namespace shakearray
