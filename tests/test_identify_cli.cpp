// `shakearray identify` (docs/architecture.md): fit.json, fit.toml and report.md from CSV,
// MTS text and .mat records; fit.toml taken by another subcommand; bad input as one line.
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_fixture.hpp"
#include "mat_read.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace shakearray {
namespace {

// The bare table's record as a lab writes it: the drive in volts (10 V full opening),
// acceleration in g, delta p in bar.
std::string table_csv(const identify::LabRecord& r) {
  std::string s = "Time,Drive,Acc,DP\n";
  char line[160];
  for (std::size_t k = 0; k < r.samples; ++k) {
    std::snprintf(line, sizeof line, "%.10g,%.9g,%.9g,%.9g\n", static_cast<double>(k) / r.fs_hz, 10.0 * r.channels[0].si[k],
                  r.channels[2].si[k] / 9.80665, r.channels[3].si[k] / 1e5);
    s += line;
  }
  return s;
}

constexpr const char* kTableChannels = R"(
[identify.channels.drive]
column = "Drive"
role = "drive"
unit = "V"
scale = 0.1
[identify.channels.acc]
column = "Acc"
role = "acceleration"
unit = "g"
[identify.channels.dp]
column = "DP"
role = "delta_p"
unit = "bar"
)";

class IdentifyCli : public Cli {
 protected:
  fs::path table_config(double duration_s, const std::string& extra = "") const {
    identify::SyntheticTable s;
    s.duration_s = duration_s;
    const auto rec = identify::synthetic_table_record(Config(), s);
    std::ofstream(dir_ / "lab.csv") << table_csv(rec);
    const fs::path cfg = dir_ / "identify.toml";
    std::ofstream(cfg) << "[identify]\ndata = \"" << (dir_ / "lab.csv").string()
                       << "\"\noutputs = [\"acc\", \"dp\"]\n" << extra << kTableChannels;
    return cfg;
  }
};

TEST_F(IdentifyCli, HydraulicFromCsvWritesFitJsonTomlAndReportThatFreqTakes) {
  const fs::path cfg = table_config(10.0, "domain = \"frequency\"\n");
  const fs::path out = dir_ / "fit";
  // Start 20 % off in mass: the fit has to move it.
  const RunResult r = run({"identify", "--config", cfg.string(), "--set", "table.mass_kg=7200", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(out / "fit.json"));
  EXPECT_EQ(j["kind"], "hydraulic");
  EXPECT_EQ(j["converged"], true);
  ASSERT_EQ(j["parameters"].size(), 6u);
  for (const auto& p : j["parameters"]) {
    EXPECT_TRUE(p.contains("name") && p.contains("value") && p.contains("std") && p.contains("unit") &&
                p.contains("identifiable"))
        << p.dump();
    EXPECT_EQ(p["identifiable"], true) << p.dump();
  }
  EXPECT_NEAR(j["parameters"][0]["value"].get<double>() / 6000.0, 1.0, 0.02);
  EXPECT_GT(j["fit_percent"]["acc"].get<double>(), 90.0);
  EXPECT_EQ(j["data"]["samples"], 40960);
  EXPECT_NEAR(j["data"]["sample_rate_hz"].get<double>(), 4096.0, 0.01);
  const std::string report = slurp(out / "report.md");
  EXPECT_NE(report.find("| mass_kg |"), std::string::npos);
  for (const char* png : {"time.png", "residuals.png", "frf_acc.png", "frf_dp.png", "coherence.png"}) {
    ASSERT_TRUE(fs::exists(out / png)) << png;
    EXPECT_GT(fs::file_size(out / png), 10000u) << png;
    EXPECT_NE(report.find(png), std::string::npos) << png;
  }
  // fit.toml is a configuration fragment: freq runs on it, with the fitted mass.
  const fs::path freq = dir_ / "freq";
  const RunResult f = run({"freq", "--no-plots", "--config", (out / "fit.toml").string(), "--set", "freq.points=5",
                           "--out", freq.string()});
  ASSERT_EQ(f.rc, 0) << f.err;
  const auto cfgj = nlohmann::json::parse(slurp(freq / "config.json"));
  EXPECT_NEAR(cfgj["tables"][0]["mass_kg"].get<double>(), j["parameters"][0]["value"].get<double>(), 1e-6 * 6000.0)
      << cfgj["tables"][0].dump();
}

TEST_F(IdentifyCli, TransferFromAnMtsTextExport) {
  identify::SyntheticTransfer s;
  s.duration_s = 30.0;
  const auto rec = identify::synthetic_transfer_record(s);
  std::string text = "MTS 793 export\nStation: array A\nTime\tCommand\tResponse\nsec\tm/s2\tm/s2\n";
  char line[120];
  for (std::size_t k = 0; k < rec.samples; ++k) {
    std::snprintf(line, sizeof line, "%.10g\t%.9g\t%.9g\n", static_cast<double>(k) / rec.fs_hz, rec.channels[0].si[k],
                  rec.channels[1].si[k]);
    text += line;
  }
  std::ofstream(dir_ / "export.txt") << text;
  std::ofstream(dir_ / "t.toml") << "[identify]\ndata = \"" << (dir_ / "export.txt").string()
                                 << "\"\ntime = \"Time\"\nkind = \"transfer\"\ndomain = \"frequency\"\ninput = \"cmd\"\n"
                                    "outputs = [\"resp\"]\nband_hz = [0.5, 200.0]\nsegment_s = 4.0\n"
                                    "[identify.channels.cmd]\ncolumn = \"Command\"\nrole = \"reference\"\n"
                                    "[identify.channels.resp]\ncolumn = \"Response\"\nrole = \"acceleration\"\n";
  const fs::path out = dir_ / "tf";
  const RunResult r = run({"identify", "--no-plots", "--format", "mat", "--config", (dir_ / "t.toml").string(),
                           "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(out / "fit.json"));
  {
    // identify.mat: fit.json's struct, its parameters with their standard errors
    testing::MatReader mat(out / "identify.mat");
    ASSERT_TRUE(mat.open());
    const matvar_t* fit = mat["fit"];
    EXPECT_EQ(testing::field_number(fit, "gain"), j["gain"].get<double>());
    const matvar_t* params = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(fit), "parameters", 0);
    ASSERT_NE(params, nullptr);
    ASSERT_EQ(params->class_type, MAT_C_STRUCT);  // a struct of columns, a parameter a row
    const std::vector<double> std_errors = testing::field_values(params, "std");
    ASSERT_EQ(std_errors.size(), j["parameters"].size());
    for (std::size_t k = 0; k < std_errors.size(); ++k) EXPECT_EQ(std_errors[k], j["parameters"][k]["std"].get<double>());
  }
  EXPECT_EQ(j["data"]["format"], "mts");
  EXPECT_NEAR(j["gain"].get<double>(), 2.0, 0.02);
  ASSERT_EQ(j["poles"].size(), 1u);
  EXPECT_NEAR(j["poles"][0]["frequency_hz"].get<double>(), 20.0, 0.2);
  EXPECT_NEAR(j["delay_s"].get<double>(), 5.0 / 1024.0, 1e-4);
  EXPECT_GT(j["bandwidth_hz"].get<double>(), 20.0);
  // Acceleration to acceleration: the table's tracking, so fit.toml is a transfer table that
  // freq runs, with the fitted delay.
  const std::string toml = slurp(out / "fit.toml");
  EXPECT_NE(toml.find("[table]\nmodel = \"transfer\"\ndelay_s = "), std::string::npos) << toml;
  Config fitted;
  fitted.merge_model_file(out / "fit.toml");
  const ModelParams m = fitted.model();
  ASSERT_TRUE(m.lti.has_value());
  EXPECT_NEAR(m.lti->delay_s[0], 5.0 / 1024.0, 1e-4);
  const RunResult f = run({"freq", "--no-plots", "--config", (out / "fit.toml").string(), "--set", "freq.points=5",
                           "--out", (dir_ / "freq").string()});
  EXPECT_EQ(f.rc, 0) << f.err;
  // From the command to a force: no table model, said in one line.
  std::string force_cfg = slurp(dir_ / "t.toml");
  force_cfg.replace(force_cfg.rfind("role = \"acceleration\""), 21, "role = \"force\"\nunit = \"N\"");
  std::ofstream(dir_ / "t2.toml") << force_cfg;
  const RunResult r2 = run({"identify", "--no-plots", "--config", (dir_ / "t2.toml").string(), "--out",
                            (dir_ / "tf2").string()});
  ASSERT_EQ(r2.rc, 0) << r2.err;
  EXPECT_NE(slurp(dir_ / "tf2" / "fit.toml").find("# This transfer cannot be a table's model: its input"),
            std::string::npos);
  EXPECT_NE((r2.out + r2.err).find("fit.toml holds no table model"), std::string::npos) << r2.out << r2.err;
}

TEST_F(IdentifyCli, SpecimenModesFromAMatFile) {
  identify::SyntheticSpecimen s;
  s.duration_s = 60.0;
  identify::SpecimenTruth truth;
  const auto rec = identify::synthetic_specimen_record(s, &truth);
  const fs::path mat_path = dir_ / "shake.mat";
  mat_t* mat = Mat_CreateVer(mat_path.c_str(), nullptr, MAT_FT_MAT73);
  ASSERT_NE(mat, nullptr);
  std::vector<double> t(rec.samples);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) / rec.fs_hz;
  auto put = [&](const char* name, const std::vector<double>& v) {
    std::size_t dims[2] = {v.size(), 1};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(v.data()), 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  };
  put("time", t);
  for (const auto& c : rec.channels) put(c.name.c_str(), c.si);
  Mat_Close(mat);
  std::string cfg = "[identify]\ndata = \"" + mat_path.string() +
                    "\"\nkind = \"specimen_modal\"\ndomain = \"frequency\"\nmodes = 3\ninput = \"base\"\n"
                    "outputs = [\"floor1\", \"floor2\", \"floor3\"]\nband_hz = [1.0, 50.0]\nsegment_s = 8.0\n";
  for (const char* c : {"base", "floor1", "floor2", "floor3"})
    cfg += std::string("[identify.channels.") + c + "]\nrole = \"acceleration\"\nunit = \"m/s2\"\n";
  std::ofstream(dir_ / "m.toml") << cfg;
  const fs::path out = dir_ / "modes";
  const RunResult r = run({"identify", "--no-plots", "--config", (dir_ / "m.toml").string(), "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(out / "fit.json"));
  ASSERT_EQ(j["modes"].size(), 3u);
  for (std::size_t m = 0; m < 3; ++m) {
    EXPECT_NEAR(j["modes"][m]["frequency_hz"].get<double>() / truth.frequency_hz[m], 1.0, 0.01) << m;
    EXPECT_NEAR(j["modes"][m]["damping_ratio"].get<double>() / truth.damping_ratio[m], 1.0, 0.10) << m;
  }
  // Every mode becomes the modal specimen's, which simulate and freq take: its floors are the
  // fit's outputs, the mass fractions of all modes sum to one (sum_m r_jm = 1 at every point).
  const std::string toml = slurp(out / "fit.toml");
  EXPECT_NE(toml.find("[specimen]\nmodel = \"modal\""), std::string::npos) << toml;
  Config fitted;
  fitted.merge_model_file(out / "fit.toml");
  fitted.set("array.tables=1");
  const ModalSpecimen ms = fitted.modal_specimen(1);
  ASSERT_EQ(ms.frequency_hz.size(), 3u);
  double fractions = 0.0;
  for (std::size_t m = 0; m < 3; ++m) {
    EXPECT_NEAR(ms.frequency_hz[m] / truth.frequency_hz[m], 1.0, 0.01) << m;
    fractions += ms.effective_mass_kg[m] / ms.total_mass_kg;
  }
  EXPECT_NEAR(fractions, 1.0, 0.02);
  EXPECT_EQ(ms.outputs, (std::vector<std::string>{"floor1", "floor2", "floor3"}));
  const RunResult f = run({"freq", "--no-plots", "--config", (out / "fit.toml").string(), "--set", "freq.points=5",
                           "--out", (dir_ / "freq").string()});
  EXPECT_EQ(f.rc, 0) << f.err;
}

TEST_F(IdentifyCli, BadInputEndsInOneLineAndWritesNothing) {
  const fs::path cfg = table_config(10.0);
  const fs::path out = dir_ / "bad";
  struct Case {
    std::vector<std::string> sets;
    std::string expect;
  };
  const std::vector<Case> cases{
      {{"identify.outputs=[\"acc\", \"force\"]"}, "channel 'force' is used but not described"},
      {{"identify.channels.acc.unit=\"furlong\""}, "unit 'furlong' does not parse"},
      {{"identify.channels.acc.column=\"Accel\""}, "no column 'Accel' (the columns are: Time, Drive, Acc, DP)"},
      {{"identify.kind=\"hydraulics\""}, "identify.kind 'hydraulics' is not one of"},
      {{"identify.fit=[\"mass\"]"}, "'mass' is not a hydraulic parameter"},
      {{"identify.segment_s=4.0"}, "too short"},
      {{"identify.band_hz=[0.5, 3000.0]"}, "Nyquist"},
      {{"identify.channels.acc.colour=\"red\""}, "identify.channels.acc has no parameter 'colour'"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args{"identify", "--no-plots", "--config", cfg.string()};
    for (const auto& s : c.sets) args.insert(args.end(), {"--set", s});
    args.insert(args.end(), {"--out", out.string()});
    expect_refused(args, c.expect, out);
  }
}

TEST_F(IdentifyCli, AFitThatDidNotConvergeIsMarkedExitsThreeAndLeavesAnEarlierFit) {
  const fs::path cfg = table_config(10.0, "domain = \"frequency\"\n");
  const fs::path good = dir_ / "nc";
  ASSERT_EQ(run({"identify", "--no-plots", "--config", cfg.string(), "--out", good.string()}).rc, 0);
  const std::string good_json = slurp(good / "fit.json");
  const RunResult r = run({"identify", "--no-plots", "--config", cfg.string(), "--set", "identify.max_iterations=1", "--out",
                           good.string()});
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_NE(r.err.find("did not converge"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(good / "fit.json"), good_json);  // the earlier fit is untouched
  const fs::path out = dir_ / "nc.failed";
  const auto j = nlohmann::json::parse(slurp(out / "fit.json"));
  EXPECT_EQ(j["converged"], false);
  EXPECT_EQ(j["status"], "not_converged");
  EXPECT_NE(slurp(out / "report.md").find("The fit did not converge"), std::string::npos);
  EXPECT_NE(slurp(out / "fit.toml").find("WARNING: the fit did not converge"), std::string::npos);
}

}  // namespace
}  // namespace shakearray
