// The command-line contract (docs/architecture.md): outputs of `freq`, and bad input ending in one
// line on stderr, a non-zero exit and no output folder.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "shakearray/core/loop.hpp"
#include "cli_fixture.hpp"
#include "mat_read.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

namespace fs = std::filesystem;


TEST_F(Cli, FreqOnTheDefaultWritesCsvConfigAndBodeFigures) {
  const fs::path out = dir_ / "freq";
  const RunResult r = run({"freq", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  std::ifstream csv(out / "frequency_response.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "f_hz,H11_re,H11_im,H12_re,H12_im,H21_re,H21_im,H22_re,H22_im");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 1001);
  const auto cfg = nlohmann::json::parse(slurp(out / "config.json"));
  EXPECT_EQ(cfg["array"]["tables"], 2);
  EXPECT_GT(cfg["specimen"]["derived"]["stiffness_n_per_m"].get<double>(), 0.0);
  EXPECT_EQ(cfg["closed_loop_poles"].size(), 20u);  // 9 states per table, 2 of the specimen
  for (const char* png : {"bode_reference1.png", "bode_reference2.png"}) {
    ASSERT_TRUE(fs::exists(out / png)) << png;
    EXPECT_GT(fs::file_size(out / png), 20000u) << png;
  }
}

// The figures are drawn by Python processes beside the computation (FigureBatch): one that
// fails fails the command, naming its script, and leaves no result folder behind.
TEST_F(Cli, AFigureThatFailsFailsTheCommandAndLeavesNoResult) {
  const fs::path python = dir_ / "failing_python";
  std::ofstream(python) << "#!/bin/sh\n# every figure fails: the jobs read, the first one named\ncat > /dev/null\n"
                           "echo 'failed 0 bode.py'\nexit 1\n";
  fs::permissions(python, fs::perms::owner_all);
  const fs::path out = dir_ / "freq";
  const RunResult r = run({"freq", "--set", "freq.points=20", "--out", out.string()},
                          {"SHAKEARRAY_PYTHON=" + python.string()});
  EXPECT_EQ(r.rc, 1) << r.err;
  EXPECT_NE(r.err.find("tools/bode.py failed"), std::string::npos) << r.err;
  expect_no_output_left(out);
}

TEST_F(Cli, SeveralConfigFilesOverlayInOrderThenTheSets) {
  std::ofstream(dir_ / "a.toml") << "[specimen]\nmass_kg = 7000.0\nnatural_frequency_hz = 7.0\n";
  std::ofstream(dir_ / "b.toml") << "[specimen]\nmass_kg = 8000.0\n";
  const fs::path out = dir_ / "freq";
  const RunResult r = run({"freq", "--no-plots", "--config", (dir_ / "a.toml").string(), "--config",
                           (dir_ / "b.toml").string(), "--set", "freq.points=2", "--set", "specimen.damping_ratio=0.05",
                           "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto cfg = nlohmann::json::parse(slurp(out / "config.json"));
  EXPECT_EQ(cfg["specimen"]["mass_kg"], 8000.0);             // b over a
  EXPECT_EQ(cfg["specimen"]["natural_frequency_hz"], 7.0);   // a, which b leaves
  EXPECT_EQ(cfg["specimen"]["damping_ratio"], 0.05);         // the --set, last
  EXPECT_EQ(cfg["set_by_user"]["specimen.mass_kg"], (dir_ / "b.toml").string() + ":2");
}

TEST_F(Cli, FreqCsvHoldsTheLoopResponse) {
  const fs::path out = dir_ / "freq";
  const RunResult r =
      run({"freq", "--no-plots", "--set", "specimen.mass_kg=8000", "--set", "freq.points=11", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const ClosedLoop loop = build_closed_loop(testing::model_with({"specimen.mass_kg=8000"}));
  std::ifstream csv(out / "frequency_response.csv");
  std::string line;
  std::getline(csv, line);
  int checked = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 9u);
    const Eigen::MatrixXcd H = loop.acceleration_frf(v[0]);
    EXPECT_LT(testing::rel_err({v[3], v[4]}, H(0, 1)), 1e-9);
    EXPECT_LT(testing::rel_err({v[7], v[8]}, H(1, 1)), 1e-9);
    ++checked;
  }
  EXPECT_EQ(checked, 11);
  const auto cfg = nlohmann::json::parse(slurp(out / "config.json"));
  EXPECT_EQ(cfg["specimen"]["mass_kg"], 8000.0);
  EXPECT_EQ(cfg["set_by_user"]["specimen.mass_kg"], "--set");
}

TEST_F(Cli, ExportedStateSpaceReproducesTheResponse) {
  const fs::path out = dir_ / "freq", ss_file = dir_ / "loop.json";
  const RunResult r = run({"freq", "--no-plots", "--out", out.string(), "--export-state-space", ss_file.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(ss_file));
  StateSpace s;
  auto mat = [&](const char* k) {
    const auto& rows = j[k];
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                      rows.empty() ? 0 : static_cast<Eigen::Index>(rows[0].size()));
    for (Eigen::Index a = 0; a < m.rows(); ++a)
      for (Eigen::Index b = 0; b < m.cols(); ++b)
        m(a, b) = rows[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
    return m;
  };
  s.A = mat("A");
  s.B = mat("B");
  s.C = mat("C");
  s.D = mat("D");
  for (const char* k : {"states", "inputs", "outputs"})
    for (const auto& sig : j[k]) {
      ASSERT_FALSE(sig["unit"].get<std::string>().empty());
      (k[0] == 's' ? s.states : k[0] == 'i' ? s.inputs : s.outputs).push_back({sig["name"], sig["unit"]});
    }
  ASSERT_NO_THROW(s.check_dimensions());
  EXPECT_EQ(s.inputs[0].name, "table1.reference_acceleration");
  EXPECT_EQ(s.inputs[0].unit, "m/s^2");
  const Eigen::Index a2 = s.output_index("table2.acceleration");
  const ClosedLoop loop = build_closed_loop(testing::model_with());
  for (double f : {0.5, 9.0, 40.0})
    EXPECT_LT(testing::rel_err(frequency_response(s, f)(a2, 0), loop.acceleration_frf(f)(1, 0)), 1e-9);
}

TEST_F(Cli, BadInputGivesOneLineNamingItAndLeavesNoOutput) {
  const fs::path malformed = dir_ / "malformed.toml";
  std::ofstream(malformed) << "[table]\nmass_kg = = 3\n";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"--set", "specimen.mas_kg=5"}, "unknown config key 'specimen.mas_kg'"},
      {{"--config", (dir_ / "missing.toml").string()}, "missing.toml' does not exist"},
      {{"--config", malformed.string()}, "malformed.toml:2: malformed TOML"},
      {{"--set", "table.mass_kg=-6000"}, "table.mass_kg = -6000 must be > 0"},
      {{"--set", "table.piston_area_m2=0"}, "table.piston_area_m2 = 0 must be > 0"},
      {{"--set", "table.oil_volume_m3=-2e-3"}, "table.oil_volume_m3 = -0.002 must be > 0"},
      {{"--set", "table.bulk_modulus_pa=0"}, "table.bulk_modulus_pa = 0 must be > 0"},
      {{"--set", "specimen.mass_kg=0"}, "specimen.mass_kg = 0 must be > 0"},
      {{"--set", "specimen.damping_ratio=1.2"}, "specimen.damping_ratio = 1.2 must be in [0, 1)"},
      {{"--set", "array.tables=0"}, "array.tables = 0 must be in [1, 64]"},
      {{"--set", "tvc.ka_fb_s2_per_m=0.05"}, "unstable closed loop"},
      {{"--set", "table.piston_area_m2=1e300"}, "table.piston_area_m2 = 1e+300 must be <= 1000"},
      {{"--set", "tvc.kv_fb_s_per_m=1e308"}, "a parameter is far outside any physical range"},
      {{"--set", "tvc.kv_fb_s_per_m=1e300"}, "unstable closed loop"},
      {{"--set", "nonsense"}, "must have the form key=value"},
  };
  const std::vector<std::pair<std::vector<std::string>, std::string>> compensator_cases{
      {{"--set", "compensator.name=fcc"}, "unknown compensator 'fcc' (known: none, ffc, notch, dob, rfc, ffc_adaptive, rfc_adaptive, aic, poly_extrapolation, adaptive_inverse, mcs, ats; your own loads as a plugin, --plugin FILE: docs/plugins.md)"},
      {{"--set", "compensator.name=ffc", "--set", "compensator.force_error=2"},
       "compensator.force_error = 2 must be in [-0.99, 0.99)"},
      {{"--set", "compensator.name=ffc", "--set", "compensator.force_signal=force"},
       "compensator 'ffc' needs the measured_force signal, but the loop does not measure force"},
      {{"--set", "compensator.name=dob", "--set", "compensator.cutof_hz=5"},
       "compensator 'dob' has no parameter 'cutof_hz' (its parameters: cutoff_hz, mass_error)"},
  };
  for (const auto& [args, expected] : compensator_cases)
    for (const char* sub : {"freq", "simulate"}) {
      const fs::path out = dir_ / "out";
      std::vector<std::string> a{sub, "--no-plots", "--out", out.string()};
      a.insert(a.end(), args.begin(), args.end());
      SCOPED_TRACE(std::string(sub) + " " + args.back());
      expect_refused(a, expected, out);
    }
  for (const char* sub : {"freq", "paper", "simulate"}) {
    for (const auto& [args, expected] : cases) {
      const fs::path out = dir_ / "out";
      std::vector<std::string> a{sub, "--no-plots", "--out", out.string()};
      a.insert(a.end(), args.begin(), args.end());
      const RunResult r = run(a);
      SCOPED_TRACE(std::string(sub) + " " + args.back());
      EXPECT_NE(r.rc, 0);
      EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
      EXPECT_EQ(r.err.rfind("shakearray: error: ", 0), 0u) << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
      expect_no_output_left(out);
    }
  }
}

TEST_F(Cli, NonFiniteFrequencyGridIsRefused) {
  for (const auto& [set, expected] : std::vector<std::pair<std::string, std::string>>{
           {"freq.f_max_hz=inf", "freq.f_max_hz = inf must be a finite number"},
           {"freq.f_min_hz=1e-300", "freq.f_min_hz = 1e-300 must be >= 1e-06"}}) {
    const RunResult r = run({"freq", "--no-plots", "--out", (dir_ / "out").string(), "--set", set});
    EXPECT_EQ(r.rc, 1) << set;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    expect_no_output_left(dir_ / "out");
  }
}

TEST_F(Cli, OutRefusesAFolderOfTheUsersOwnAndLeavesItAlone) {
  const fs::path mine = dir_ / "mine";
  fs::create_directories(mine);
  std::ofstream(mine / "thesis.tex") << "years of work\n";
  for (const char* sub : {"freq", "simulate", "paper"}) {
    const RunResult r = run({sub, "--no-plots", "--out", mine.string()});
    EXPECT_EQ(r.rc, 1) << sub;
    EXPECT_NE(r.err.find("is a folder ShakeArray did not write"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(mine / "thesis.tex"), "years of work\n") << sub;
  }
  // Its own earlier result it replaces.
  const fs::path out = dir_ / "out";
  ASSERT_EQ(run({"freq", "--no-plots", "--out", out.string()}).rc, 0);
  EXPECT_TRUE(fs::exists(out / ".shakearray-output"));
  EXPECT_EQ(run({"freq", "--no-plots", "--out", out.string(), "--set", "specimen.mass_kg=8000"}).rc, 0);
}

TEST_F(Cli, EmptyOutIsAUsageError) {
  const RunResult r = run({"freq", "--no-plots", "--out", ""});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--out needs a folder name, not an empty one"), std::string::npos) << r.err;
}

TEST_F(Cli, LeftoversOfDeadRunsAreRemovedAndOthersKept) {
  const fs::path out = dir_ / "out";
  // 2147483646 is beyond any Linux PID: that process is gone.
  const fs::path dead_partial = dir_ / "out.partial-2147483646", dead_old = dir_ / "out.old-2147483646";
  const fs::path not_ours = dir_ / "out.partial-2147483645";
  for (const fs::path& d : {dead_partial, dead_old, not_ours}) fs::create_directories(d);
  std::ofstream(dead_partial / ".shakearray-output") << "x\n";
  std::ofstream(dead_old / ".shakearray-output") << "x\n";
  std::ofstream(not_ours / "data.csv") << "1,2\n";
  ASSERT_EQ(run({"freq", "--no-plots", "--out", out.string()}).rc, 0);
  EXPECT_FALSE(fs::exists(dead_partial));
  EXPECT_FALSE(fs::exists(dead_old));
  EXPECT_TRUE(fs::exists(not_ours / "data.csv"));
}

TEST_F(Cli, ExportStateSpaceOntoAFolderIsRefusedBeforeAnythingIsWritten) {
  const fs::path folder = dir_ / "a_folder";
  fs::create_directories(folder);
  const RunResult r =
      run({"freq", "--no-plots", "--out", (dir_ / "out").string(), "--export-state-space", folder.string()});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("is a folder, not a file"), std::string::npos) << r.err;
  expect_no_output_left(dir_ / "out");
  EXPECT_TRUE(fs::is_empty(folder));
}

TEST_F(Cli, ExportStateSpaceWritesThroughAFifoWithoutReplacingIt) {
  const fs::path fifo = dir_ / "pipe", got = dir_ / "got.json";
  ASSERT_EQ(std::system(("mkfifo " + quote(fifo.string())).c_str()), 0);
  const std::string reader = "cat " + quote(fifo.string()) + " > " + quote(got.string()) + " &";
  ASSERT_EQ(std::system(reader.c_str()), 0);
  const RunResult r =
      run({"freq", "--no-plots", "--out", (dir_ / "out").string(), "--export-state-space", fifo.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  for (int i = 0; i < 100 && (!fs::exists(got) || fs::file_size(got) == 0); ++i) ::usleep(20000);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_NE(slurp(got).find("\"states\""), std::string::npos);
}

TEST_F(Cli, InterruptedRunLeavesNoPartialOutput) {
  const fs::path out = dir_ / "out";
  for (const char* sig : {"TERM", "INT"}) {
    const std::string cmd = quote(SHAKEARRAY_BIN) + " paper --no-plots --out " + quote(out.string()) + " 2> " +
                            quote((dir_ / "stderr").string()) + " & pid=$!; sleep 2; kill -" + sig +
                            " $pid; wait $pid; exit $?";
    const int status = std::system(("bash -c " + quote(cmd)).c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), std::string(sig) == "TERM" ? 128 + 15 : 128 + 2) << sig;
    expect_no_output_left(out);
  }
}

TEST_F(Cli, SimulateRefusesAnUnstableLoopBeforeRunningAndKeepsTheEarlierResult) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(run({"simulate", "--no-plots", "--out", out.string(), "--set", "simulate.pad_s=0.5"}).rc, 0);
  const std::string before = slurp(out / "metrics.json");
  for (const std::vector<std::string>& sets :
       std::vector<std::vector<std::string>>{{"tvc.ka_fb_s2_per_m=-1"},
                                             {"compensator.name=ffc", "compensator.inverse=free_table"},
                                             {"compensator.name=rfc", "compensator.stiffness_error=0.15"}}) {
    std::vector<std::string> a{"simulate", "--no-plots", "--out", out.string()};
    for (const auto& s : sets) a.insert(a.end(), {"--set", s});
    const RunResult r = run(a);
    EXPECT_EQ(r.rc, 1) << sets.back();
    EXPECT_EQ(r.err.rfind("shakearray: error: unstable closed loop: ", 0), 0u) << r.err;
    EXPECT_EQ(slurp(out / "metrics.json"), before);
  }
}

// The inputs that used to crash (an FFT of infinities), hang or end in a bare bad_alloc:
// each is refused at once, before any allocation, naming the key, the value and the limit.
TEST_F(Cli, SimulateRefusesRunsThatCannotBeDoneBeforeStartingThem) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"simulate.amplitude_scale=1e305"}, "simulate.amplitude_scale = 1e+305 must be <= 1000000"},
      {{"simulate.time_scale=1e-9"}, "simulate.time_scale = 1e-09 must be >= 0.001"},
      {{"simulate.pad_s=1e9"}, "simulate.pad_s = 1000000000 must be <= 10000"},
      {{"simulate.record_dt_s=1e-12"}, "its time step 1e-12 s is outside [0.0001, 10] s"},
      {{"simulate.record_dt_s=1000"}, "its time step 1000 s is outside [0.0001, 10] s"},
      {{"simulate.taper_s=100"}, "simulate.taper_s = 100 must be at most half the record's 53.74 s"},
      // Streamed, a long run takes no memory, but disk and time: 5 hours of padding
      // logged at every tick, and 64 tables on a record stretched 400 times.
      {{"simulate.pad_s=9000", "simulate.log_decimation=1"},
       "simulate: time_history.csv would take about 19.6 GiB (7.395e+07 rows of 19 values)"},
      {{"simulate.time_scale=400", "array.tables=64"},
       "simulate: the run would take 8.806e+07 ticks on 64 tables (2.15e+04 s at 4096 Hz)"},
  };
  for (const auto& [sets, expected] : cases) {
    std::vector<std::string> args{"simulate", "--no-plots", "--out", (dir_ / "out").string()};
    for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
    SCOPED_TRACE(sets.front());
    expect_refused(args, expected, dir_ / "out");
  }
}

TEST_F(Cli, PaperNeedsASpecimen) {
  const RunResult r = run({"paper", "--no-plots", "--out", (dir_ / "out").string(), "--set", "specimen.model=none"});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("paper studies a specimen between the tables"), std::string::npos) << r.err;
  expect_no_output_left(dir_ / "out");
}

TEST_F(Cli, PaperNeedsTwoTables) {
  const RunResult r = run({"paper", "--no-plots", "--out", (dir_ / "out").string(), "--set", "array.tables=1"});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("array.tables = 1 must be >= 2"), std::string::npos) << r.err;
  expect_no_output_left(dir_ / "out");
}

TEST_F(Cli, PaperRefusesAPlantChange) {
  const RunResult r = run({"paper", "--no-plots", "--out", (dir_ / "out").string(), "--set", "simulate.change_at_s=3",
                           "--set", "simulate.change=[\"table.mass_kg=5000\"]"});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("simulate.change_at_s must be < 0 here"), std::string::npos) << r.err;
  expect_no_output_left(dir_ / "out");
}

TEST_F(Cli, UnstableLoopNamesThePoles) {
  const RunResult r = run({"freq", "--no-plots", "--out", (dir_ / "out").string(), "--set", "tvc.ka_fb_s2_per_m=0.05"});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("pole(s) in the right half-plane: +"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" Hz)"), std::string::npos) << r.err;
}

TEST_F(Cli, AFailedRunLeavesAnEarlierResultUntouched) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(run({"freq", "--no-plots", "--out", out.string()}).rc, 0);
  const std::string before = slurp(out / "frequency_response.csv");
  const RunResult bad = run({"freq", "--no-plots", "--out", out.string(), "--set", "table.mass_kg=0"});
  EXPECT_NE(bad.rc, 0);
  EXPECT_EQ(slurp(out / "frequency_response.csv"), before);
}

// Scale: a long record runs in memory that barely grows with it. Peak resident
// memory of `simulate` on a 1-minute and a 10-minute record at 4096 Hz: the 9 minutes more
// (2.2 million ticks) may add the Fourier-amplitude metric's decimated record and its FFT
// (about 8 bytes a tick for two tables, 17 MB measured), less than 24 MB, where holding the
// references and the log would add 96 bytes a tick, 212 MB. (Skipped under
// AddressSanitizer, whose quarantine keeps freed memory resident.)
// A long run's memory and output: tests/test_long_run.cpp.

TEST_F(Cli, SimulateOnTheDefaultWritesHistoryMetricsAndFigures) {
  const fs::path out = dir_ / "sim";
  const RunResult r = run({"simulate", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  std::ifstream csv(out / "time_history.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_s,table1.reference_acceleration_m_s2,table1.reference_displacement_m,table1.displacement_m,"
                         "table1.velocity_m_s,table1.acceleration_m_s2",
                         0),
            0u)
      << header;
  const auto m = nlohmann::json::parse(slurp(out / "metrics.json"));
  EXPECT_EQ(m["status"], "ok");
  EXPECT_EQ(m["record"]["samples"], 2688);
  EXPECT_EQ(m["tables"].size(), 2u);
  EXPECT_GT(m["tables"][0]["acceleration"]["nrms_error_percent_J2"].get<double>(), 0.0);
  EXPECT_EQ(m["synchronization"].size(), 1u);
  EXPECT_TRUE(fs::exists(out / "config.json"));
  EXPECT_GT(fs::file_size(out / "acceleration.png"), 20000u);
}

TEST_F(Cli, SimulateRefusesARecordBeyondTheStrokeSayingByHowMuch) {
  const RunResult r =
      run({"simulate", "--no-plots", "--out", (dir_ / "out").string(), "--set", "simulate.amplitude_scale=1.0"});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("beyond table.stroke_m = 0.25 m"), std::string::npos) << r.err;
  expect_no_output_left(dir_ / "out");
}

TEST_F(Cli, SimulateRefusesAMalformedRecordNamingTheLine) {
  const fs::path rec = dir_ / "bad.dat";
  std::ofstream(rec) << "0 0.1\n0.01 0.2\n0.02 oops\n";
  const RunResult r = run({"simulate", "--no-plots", "--out", (dir_ / "out").string(), "--set",
                           "simulate.record=\"" + rec.string() + "\""});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("bad.dat:3: 'oops' is not a number"), std::string::npos) << r.err;
  expect_no_output_left(dir_ / "out");
}

TEST_F(Cli, DivergingSimulationKeepsItsSamplesBesideAnEarlierResult) {
  // An adaptive compensator is not in the check before the run; with this gain the
  // adaptive notch drives the loop unstable within a fraction of a second.
  const fs::path out = dir_ / "out", failed = dir_ / "out.failed";
  ASSERT_EQ(run({"simulate", "--no-plots", "--out", out.string()}).rc, 0);
  const std::string good = slurp(out / "metrics.json");
  // (With a trailing slash: the failed run still goes beside DIR, not into it.)
  // (The fallback, which would catch it, is off.)
  const RunResult r = run({"simulate", "--no-plots", "--out", out.string() + "/", "--set", "compensator.name=notch",
                           "--set", "compensator.gain_s2_per_m=1", "--set", "safety.fallback=false"});
  ASSERT_EQ(r.rc, 3) << r.err;
  EXPECT_NE(r.err.find("simulation diverged at t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(failed.string()), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "metrics.json"), good);  // the earlier result, untouched
  EXPECT_FALSE(fs::exists(out / ".failed"));
  const auto m = nlohmann::json::parse(slurp(failed / "metrics.json"));
  EXPECT_EQ(m["status"], "diverged");
  EXPECT_GT(m["stopped_at_s"].get<double>(), 0.0);
}

TEST_F(Cli, SimulateRefusesAnUnstableDigitalLoopBeforeRunning) {
  // Stable in the continuous view, unstable with 40 samples (9.8 ms) of computational delay.
  const fs::path out = dir_ / "out";
  const RunResult r = run({"simulate", "--no-plots", "--out", out.string(), "--set", "simulate.delay_samples=40"});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("unstable digital loop at 4096 Hz with a 40-sample delay"), std::string::npos) << r.err;
  expect_no_output_left(out);
  EXPECT_FALSE(fs::exists(dir_ / "out.failed"));
}

TEST_F(Cli, CompensatorsListsEveryOneWithParametersUnitsAndDefaults) {
  const RunResult r = run({"compensators"});
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* s : {"\nffc\n", "\nnotch\n", "\ndob\n", "\nrfc\n", "force_error", "default 300 [Hz]"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

TEST_F(Cli, FreqWithFfcWritesTheCompensatedLoopAndItsParameters) {
  const fs::path out = dir_ / "freq";
  const RunResult r = run({"freq", "--no-plots", "--out", out.string(), "--set", "compensator.name=ffc", "--set",
                           "compensator.force_error=0.15"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto cfg = nlohmann::json::parse(slurp(out / "config.json"));
  EXPECT_EQ(cfg["compensator"]["name"], "ffc");
  EXPECT_EQ(cfg["compensator"]["force_error"], 0.15);
  EXPECT_EQ(cfg["compensator"]["inverse"], "given_motion");  // the default, resolved
  EXPECT_GT(cfg["closed_loop_poles"].size(), 20u);           // the compensator's states are in the loop
}

TEST_F(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run({"frequency"}).rc, 2);
  EXPECT_EQ(run({"freq", "--bogus"}).rc, 2);
  EXPECT_EQ(run({}).rc, 2);
  EXPECT_EQ(run({"--help"}).rc, 0);
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

// `shakearray iterate`: the files of the contract; a refused matrix, a drive
// beyond saturation, a record beyond the stroke, each with a clear message, DIR left alone
// and what was done in DIR.failed; simulate plays the drive back.
TEST_F(Cli, IterateWritesItsFilesAndSimulatePlaysTheDriveBack) {
  const fs::path out = dir_ / "it";
  const RunResult r =
      run({"iterate", "--no-plots", "--format", "mat", "--out", out.string(), "--set", "iterate.online=\"\""});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("reached the target"), std::string::npos) << r.out;
  {
    // iterate.mat: iterate.json's struct, and the best drive as drive.csv holds it (its
    // values written to round trip: bit for bit)
    testing::MatReader mat(out / "iterate.mat");
    ASSERT_TRUE(mat.open());
    const matvar_t* it = mat["iterate"];
    ASSERT_NE(it, nullptr);
    EXPECT_EQ(testing::field_number(it, "beta"),
              nlohmann::json::parse(slurp(out / "iterate.json"))["beta"].get<double>());
    const std::vector<std::string> names = mat.texts("channels");
    ASSERT_EQ(names.size(), 7u);
    EXPECT_EQ(names[1], "table1.drive_acceleration_m_s2");
    const std::vector<double> data = mat.values("data");
    const std::vector<std::vector<double>> rows = testing::numbers(testing::split_csv(slurp(out / "drive.csv")).rows);
    ASSERT_EQ(data.size(), rows.size() * 7);
    for (std::size_t k = 0; k < rows.size(); k += 97)
      for (std::size_t c = 1; c < 7; ++c) ASSERT_EQ(data[c * rows.size() + k], rows[k][c]) << k << " " << c;
  }
  for (const char* f : {"iterations.csv", "drive.csv", "matrix.csv", "iterate.json", "report.md", "config.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const std::string csv = slurp(out / "iterations.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "iteration,table,nrms_error_pct,peak_error_pct,delay_ms,sync_error_pct,peak_drive,fas_error_pct,"
            "displacement_nrms_pct,measured_band_nrms_pct,status");
  EXPECT_NE(csv.find("\n0,1,"), std::string::npos);
  EXPECT_NE(csv.find("\n1,2,"), std::string::npos);
  const std::string drive = slurp(out / "drive.csv");
  EXPECT_EQ(drive.substr(0, drive.find('\n')),
            "t_s,table1.drive_acceleration_m_s2,table1.drive_velocity_m_s,table1.drive_displacement_m,"
            "table2.drive_acceleration_m_s2,table2.drive_velocity_m_s,table2.drive_displacement_m");
  const fs::path sim = dir_ / "sim";
  const RunResult p = run({"simulate", "--no-plots", "--out", sim.string(), "--set",
                           "simulate.drive=\"" + (out / "drive.csv").string() + "\""});
  ASSERT_EQ(p.rc, 0) << p.err;
  const std::string metrics = slurp(sim / "metrics.json");
  EXPECT_NE(metrics.find("nrms_error_percent_J2"), std::string::npos);
  // A drive for another table count is refused naming the file.
  const RunResult three = run({"simulate", "--no-plots", "--out", (dir_ / "sim3").string(), "--set",
                               "simulate.drive=\"" + (out / "drive.csv").string() + "\"", "--set", "array.tables=3"});
  EXPECT_EQ(three.rc, 1);
  EXPECT_NE(three.err.find("drive.csv line 1: the header must be"), std::string::npos) << three.err;
}

TEST_F(Cli, IterateReportsAnIllConditionedMatrixASaturatingDriveAndTheStroke) {
  const fs::path out = dir_ / "it";
  const RunResult cond = run({"iterate", "--no-plots", "--out", out.string(), "--set", "iterate.online=\"\"", "--set",
                              "iterate.max_condition=1.5"});
  EXPECT_EQ(cond.rc, 3);
  EXPECT_NE(cond.err.find("badly conditioned at "), std::string::npos) << cond.err;
  EXPECT_NE(cond.err.find(" Hz (condition number "), std::string::npos) << cond.err;
  EXPECT_EQ(std::count(cond.err.begin(), cond.err.end(), '\n'), 1) << cond.err;
  EXPECT_FALSE(fs::exists(out));
  const fs::path failed = dir_ / "it.failed";
  EXPECT_TRUE(fs::exists(failed / "matrix.csv"));
  EXPECT_FALSE(fs::exists(failed / "drive.csv"));

  const RunResult sat = run({"iterate", "--no-plots", "--out", out.string(), "--set", "iterate.online=\"\"", "--set",
                             "simulate.drive_limit=0.03"});
  EXPECT_EQ(sat.rc, 3);
  EXPECT_NE(sat.err.find("beyond simulate.drive_limit = 0.03"), std::string::npos) << sat.err;
  EXPECT_NE(sat.err.find("no drive to keep"), std::string::npos) << sat.err;
  EXPECT_TRUE(fs::exists(failed / "iterations.csv"));
  EXPECT_FALSE(fs::exists(out));

  // The target fits the stroke (0.0919 m) and the corrected drive of run 1 does not (0.0926 m): the
  // iteration stops there and keeps run 0.
  const RunResult stroke = run({"iterate", "--no-plots", "--out", out.string(), "--set", "iterate.online=\"\"", "--set",
                                "table.stroke_m=0.0921"});
  EXPECT_EQ(stroke.rc, 3);
  EXPECT_NE(stroke.err.find("run 1 failed (table 2's drive: the record needs"), std::string::npos) << stroke.err;
  EXPECT_NE(stroke.err.find("kept run 0"), std::string::npos) << stroke.err;
  EXPECT_NE(slurp(failed / "iterations.csv").find("\n1,2,nan,nan,nan,nan,nan,nan,nan,nan,failed"), std::string::npos);
  EXPECT_TRUE(fs::exists(failed / "drive.csv"));
  expect_refused({"iterate", "--no-plots", "--out", out.string(), "--set", "table.stroke_m=0.005"}, "stroke", out);
  expect_refused({"iterate", "--no-plots", "--out", out.string(), "--set", "iterate.beta=2.5"}, "iterate.beta", out);
  expect_refused({"iterate", "--no-plots", "--out", out.string(), "--set", "iterate.mode=\"half\""}, "iterate.mode",
                 out);
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

TEST_F(Cli, TuneWritesItsFilesAndEverySubcommandTakesTheFragment) {
  const fs::path out = dir_ / "tu";
  const RunResult r = run({"tune", "--no-plots", "--format", "mat", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* f : {"tuned.toml", "tune.json", "trajectory.csv", "report.md", "config.json", "tune.mat"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  {
    // tune.mat: tune.json's struct and the trajectory's table
    testing::MatReader mat(out / "tune.mat");
    ASSERT_TRUE(mat.open());
    const nlohmann::json j = nlohmann::json::parse(slurp(out / "tune.json"));
    EXPECT_EQ(testing::field_number(mat["tune"], "evaluations"), j["evaluations"].get<double>());
    EXPECT_EQ(testing::field_number(mat["tune"], "objective_final"), j["objective_final"].get<double>());
    EXPECT_EQ(mat.texts("channels"), (std::vector<std::string>{"evaluation", "objective", "best"}));
    EXPECT_EQ(mat.values("data").size(), 3 * static_cast<std::size_t>(j["evaluations"].get<int>()));
  }
  const std::string json = slurp(out / "tune.json");
  for (const char* key : {"\"algorithm\": \"LN_COBYLA\"", "\"evaluations\"", "\"objective_initial\"", "\"objective_final\"",
                          "\"stopped\"", "\"constraints\"", "\"satisfied\"", "\"parameters\"", "\"lower\"",
                          "\"upper\"", "\"trajectory\"", "\"validation\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("## Validation"), std::string::npos);
  EXPECT_NE(md.find("record: simulate.record=\"kobe_1995_jma_fn_fp.txt\""), std::string::npos);
  for (const char* sub : {"freq", "simulate"}) {
    const RunResult s = run({sub, "--no-plots", "--config", (out / "tuned.toml").string(), "--out",
                             (dir_ / sub).string()});
    EXPECT_EQ(s.rc, 0) << sub << ": " << s.err;
  }
  EXPECT_NE(slurp(dir_ / "freq" / "config.json").find("kd_fb_per_m"), std::string::npos);
}

TEST_F(Cli, TuneRefusesBadInputAndReportsAnInfeasibleSearch) {
  const fs::path out = dir_ / "tu";
  const RunResult unknown = run({"tune", "--no-plots", "--out", out.string(), "--set",
                                 "tune.parameters=[\"tvc_design.pair_frequncy_hz\", \"tvc_design.pair_damping_ratio\", "
                                 "\"tvc_design.displacement_pole_hz\"]"});
  EXPECT_NE(unknown.rc, 0);
  EXPECT_NE(unknown.err.find("did you mean 'tvc_design.pair_frequency_hz'?"), std::string::npos) << unknown.err;
  EXPECT_EQ(std::count(unknown.err.begin(), unknown.err.end(), '\n'), 1) << unknown.err;
  const RunResult budget = run({"tune", "--no-plots", "--out", out.string(), "--set", "tune.max_evaluations=0"});
  EXPECT_NE(budget.rc, 0);
  EXPECT_NE(budget.err.find("tune.max_evaluations = 0"), std::string::npos) << budget.err;
  const RunResult algo = run({"tune", "--no-plots", "--out", out.string(), "--set", "tune.algorithm=\"LN_NEWTON\""});
  EXPECT_NE(algo.rc, 0);
  EXPECT_NE(algo.err.find("is not an NLopt algorithm"), std::string::npos) << algo.err;
  expect_no_output_left(out);
  const RunResult never = run({"tune", "--no-plots", "--out", out.string(), "--set", "tune.parameters=[\"tvc.kd_fb_per_m\"]",
                               "--set", "tune.lower=[-20.0]", "--set", "tune.upper=[-1.0]", "--set", "tune.initial=[-5.0]",
                               "--set", "tune.max_evaluations=30", "--set", "tune.validation_records=[]", "--set",
                               "tune.validation_specimens=[]"});
  EXPECT_EQ(never.rc, 3);
  EXPECT_NE(never.err.find("no feasible point"), std::string::npos) << never.err;
  EXPECT_NE(never.err.find("least_damping_ratio"), std::string::npos) << never.err;
  EXPECT_EQ(std::count(never.err.begin(), never.err.end(), '\n'), 1) << never.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::exists(dir_ / "tu.failed" / "tune.json"));
  EXPECT_NE(slurp(dir_ / "tu.failed" / "tuned.toml").find("INFEASIBLE"), std::string::npos);
}

}  // namespace
}  // namespace shakearray
