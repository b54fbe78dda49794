// Your lab as the plant, end to end through the command line: a synthetic lab (a table
// under its own controller with a delay, a two-mode specimen; identify/synthetic.hpp) is
// identified from one record, its fit.toml files become the plant, and a held-out record
// replayed through them reproduces the lab's response (`validate`).
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_fixture.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace shakearray {
namespace {

// The [identify] channel map of the lab's CSV export.
std::string channel_map(const fs::path& data) {
  std::string s = "[identify]\ndata = \"" + data.string() + "\"\ntime = \"time\"\n";
  for (const auto& [name, role, unit] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"xref", "reference", "m"}, {"x", "displacement", "m"}, {"a", "acceleration", "m/s2"},
           {"floor1", "acceleration", "m/s2"}, {"floor2", "acceleration", "m/s2"}})
    s += "[identify.channels." + name + "]\nrole = \"" + role + "\"\nunit = \"" + unit + "\"\n";
  return s;
}

class LabPlant : public Cli {};

TEST_F(LabPlant, IdentifiedTableAndSpecimenReproduceAHeldOutRecordWithinTwoPercent) {
  identify::SyntheticLab lab;
  lab.duration_s = 120.0;  // two minutes of noise, a usual identification run
  const identify::LabRecord train = identify::synthetic_lab_record(lab);
  lab.duration_s = 60.0;
  // Held out: another reference, and the truth's own response (no noise), which the
  // identified lab must reproduce.
  lab.seed = 99;
  lab.snr_db = 300.0;
  const identify::LabRecord held = identify::synthetic_lab_record(lab);
  identify::write_lab_csv(dir_ / "train.csv", train);
  identify::write_lab_csv(dir_ / "held.csv", held);
  std::ofstream(dir_ / "map.toml") << channel_map(dir_ / "train.csv");

  // The table's tracking: reference to displacement, a pair and a real pole with a delay.
  const RunResult t = run({"identify", "--no-plots", "--config", (dir_ / "map.toml").string(), "--set",
                           "identify.kind=\"transfer\"", "--set", "identify.domain=\"frequency\"", "--set",
                           "identify.input=\"xref\"", "--set", "identify.outputs=[\"x\"]", "--set", "identify.poles=3",
                           "--set", "identify.band_hz=[0.5, 40.0]", "--set", "identify.segment_s=8.0", "--out",
                           (dir_ / "table").string()});
  ASSERT_EQ(t.rc, 0) << t.err;
  // The specimen's modes: table acceleration to the floors, in the time domain with the
  // first-order hold (a recorded acceleration is smooth between its samples).
  const RunResult m = run({"identify", "--no-plots", "--config", (dir_ / "map.toml").string(), "--set",
                           "identify.kind=\"specimen_modal\"", "--set", "identify.domain=\"time\"", "--set", "identify.hold=\"foh\"", "--set",
                           "identify.input=\"a\"", "--set", "identify.outputs=[\"floor1\", \"floor2\"]", "--set",
                           "identify.modes=2", "--set", "identify.band_hz=[1.5, 30.0]", "--set",
                           "identify.segment_s=8.0", "--out", (dir_ / "specimen").string()});
  ASSERT_EQ(m.rc, 0) << m.err;
  const std::string table_toml = slurp(dir_ / "table" / "fit.toml");
  ASSERT_NE(table_toml.find("model = \"transfer\""), std::string::npos) << table_toml;
  ASSERT_NE(slurp(dir_ / "specimen" / "fit.toml").find("model = \"modal\""), std::string::npos);

  // The held-out record through the identified lab.
  std::ofstream(dir_ / "validate.toml") << "[array]\ntables = 1\n[validate]\nrecords = [\"" << (dir_ / "held.csv").string()
                                        << "\"]\nreference = \"xref\"\ncompare = [\"x\", \"floor1\", \"floor2\"]\n"
                                           "min_fit_percent = 90.0\n";
  const RunResult v = run({"validate", "--config", (dir_ / "map.toml").string(), "--config",
                           (dir_ / "table" / "fit.toml").string(), "--config", (dir_ / "specimen" / "fit.toml").string(),
                           "--config", (dir_ / "validate.toml").string(), "--out", (dir_ / "val").string()});
  ASSERT_EQ(v.rc, 0) << v.err << v.out;
  const auto j = nlohmann::json::parse(slurp(dir_ / "val" / "validate.json"));
  ASSERT_EQ(j["records"].size(), 1u);
  for (const auto& c : j["records"][0]["channels"]) {
    SCOPED_TRACE(c["channel"].get<std::string>());
    EXPECT_LT(c["nrmse_percent"].get<double>(), 2.0);
    EXPECT_LT(std::abs(c["j1_delay_ms"].get<double>()), 0.5);
  }
  EXPECT_TRUE(fs::exists(dir_ / "val" / "overlay_1_floor2.png"));
  EXPECT_TRUE(fs::exists(dir_ / "val" / "error_spectrum_1_x.png"));
  EXPECT_NE(slurp(dir_ / "val" / "report.md").find("| held.csv | floor1 [m/s^2] |"), std::string::npos);

  // simulate takes the held-out record's reference at its own rate.
  const RunResult s = run({"simulate", "--no-plots", "--config", (dir_ / "map.toml").string(), "--config",
                           (dir_ / "table" / "fit.toml").string(), "--config", (dir_ / "specimen" / "fit.toml").string(),
                           "--set", "array.tables=1", "--set", "simulate.record=\"" + (dir_ / "held.csv").string() + "\"",
                           "--set", "simulate.record_format=\"lab\"", "--set", "simulate.record_column=\"xref\"", "--out",
                           (dir_ / "sim").string()});
  ASSERT_EQ(s.rc, 0) << s.err;
  EXPECT_NE(slurp(dir_ / "sim" / "time_history.csv").find("specimen.floor2.acceleration_m_s2"), std::string::npos);

  // A bar the model does not reach exits 3, its results written all the same.
  const RunResult strict = run({"validate", "--no-plots", "--config", (dir_ / "map.toml").string(), "--config",
                                (dir_ / "table" / "fit.toml").string(), "--config", (dir_ / "validate.toml").string(),
                                "--set", "validate.min_fit_percent=99.99", "--out", (dir_ / "val2").string()});
  EXPECT_EQ(strict.rc, 3) << strict.err;
  EXPECT_NE(strict.err.find("below validate.min_fit_percent"), std::string::npos) << strict.err;
  EXPECT_TRUE(fs::exists(dir_ / "val2" / "validate.json"));
}

}  // namespace
}  // namespace shakearray
