// `shakearray bench`: the tiny suite from the command line, killed with SIGKILL and
// resumed, sharded and merged, and its usage errors.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "cli_fixture.hpp"
#include "results_csv.hpp"

namespace shakearray {
namespace {

const fs::path kTiny = fs::path(SHAKEARRAY_SOURCE_DIR) / "tests" / "data" / "suite_tiny.toml";
const fs::path kTinyResults = fs::path(SHAKEARRAY_SOURCE_DIR) / "tests" / "data" / "suite_tiny_results.csv";

std::size_t lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST_F(Cli, BenchRunsTheTinySuiteWithItsTableAndSummary) {
  const fs::path out = dir_ / "b";
  const RunResult r = run({"bench", "--suite", kTiny.string(), "--out", out.string(), "--jobs", "2", "--no-plots"});
  ASSERT_EQ(r.rc, 0) << r.err;
  // 5 rows are another's run, computed once: TVC alone reads no sensor, so its alpha x gamma
  // plane is one run (3 rows more), and the DOB reads no force signal, so gamma changes
  // nothing (2). The stored table, computed before runs were shared, agrees with them.
  EXPECT_NE(r.out.find("bench: 24 runs (24 now, 0 from an earlier call; 5 of them the same run as another row)"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(testing::results_differ_beyond_rounding(slurp(out / "results.csv"), slurp(kTinyResults)), "");
  EXPECT_NE(slurp(out / "summary.md").find("# Robustness suite \"tiny\": 24 runs"), std::string::npos);
  EXPECT_NE(slurp(out / "manifest.json").find("\"complete\": true"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / ".shakearray-output"));
  // Every run's starting point, resolved: the suite's set included.
  EXPECT_NE(slurp(out / "config.json").find("\"drive_saturation\": true"), std::string::npos);
  // Not on a terminal: plain progress lines, the last at 100 %.
  EXPECT_NE(r.err.find("bench: 24/24 runs (100 %)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
}

TEST_F(Cli, BenchKilledBySigkillResumesToTheSameTable) {
  const fs::path out = dir_ / "k";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string o = out.string(), s = kTiny.string();
    freopen("/dev/null", "w", stderr);
    execl(SHAKEARRAY_BIN, SHAKEARRAY_BIN, "bench", "--suite", s.c_str(), "--out", o.c_str(), "--jobs", "1",
          "--no-plots", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once a few rows are in (the header and 3 rows), long before its 24.
  const auto t0 = std::chrono::steady_clock::now();
  while (lines(slurp(out / "results.csv")) < 4 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the suite finished before it could be killed";
  const std::string cut = slurp(out / "results.csv");
  ASSERT_LT(lines(cut), 25u);
  const RunResult resumed =
      run({"bench", "--suite", kTiny.string(), "--out", out.string(), "--jobs", "2", "--no-plots"});
  ASSERT_EQ(resumed.rc, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("from an earlier call"), std::string::npos);
  const std::string whole = slurp(out / "results.csv");
  EXPECT_EQ(testing::results_differ_beyond_rounding(whole, slurp(kTinyResults)), "");
  // What the killed run had written whole was kept.
  const std::size_t kept = cut.rfind('\n') + 1;
  EXPECT_EQ(whole.substr(0, kept), cut.substr(0, kept));
}

// With its figures, drawn by the command's figure processes (FigureBatch) and put in place
// once all are drawn: the summary links each, and no temporary file is left.
TEST_F(Cli, BenchDrawsItsFiguresIntoTheSuitesFolder) {
  const fs::path out = dir_ / "b";
  const RunResult r = run({"bench", "--suite", kTiny.string(), "--out", out.string(), "--jobs", "2"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string summary = slurp(out / "summary.md");
  for (const char* png : {"heatmap_j2.png", "box_j2.png", "box_h12.png", "box_h11.png"}) {
    ASSERT_TRUE(fs::exists(out / png)) << png;
    EXPECT_GT(fs::file_size(out / png), 10000u) << png;
    EXPECT_NE(summary.find(std::string("(") + png + ")"), std::string::npos) << png;
  }
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST_F(Cli, BenchShardsMergeIntoTheWholeTable) {
  for (const char* k : {"1", "2", "3"}) {
    const RunResult r = run({"bench", "--suite", kTiny.string(), "--out", (dir_ / ("s" + std::string(k))).string(),
                             "--shard", std::string(k) + "/3", "--no-plots"});
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("a shard"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir_ / ("s" + std::string(k)) / "summary.md"));
  }
  const RunResult m = run({"bench", "merge", (dir_ / "s3").string(), (dir_ / "s1").string(), (dir_ / "s2").string(),
                           "--out", (dir_ / "m").string(), "--no-plots"});
  ASSERT_EQ(m.rc, 0) << m.err;
  EXPECT_EQ(testing::results_differ_beyond_rounding(slurp(dir_ / "m" / "results.csv"), slurp(kTinyResults)), "");
  EXPECT_TRUE(fs::exists(dir_ / "m" / "summary.md"));
  EXPECT_EQ(slurp(dir_ / "m" / "config.json"), slurp(dir_ / "s1" / "config.json"));
  // Two of three shards: refused, naming what is missing; nothing written.
  const RunResult part = run(
      {"bench", "merge", (dir_ / "s1").string(), (dir_ / "s2").string(), "--out", (dir_ / "p").string(), "--no-plots"});
  EXPECT_EQ(part.rc, 1);
  EXPECT_NE(part.err.find("missing"), std::string::npos) << part.err;
  EXPECT_EQ(lines(part.err), 1u) << part.err;
  EXPECT_FALSE(fs::exists(dir_ / "p"));
}

TEST_F(Cli, BenchRefusesBadInputInOneLine) {
  const fs::path out = dir_ / "x";
  auto one_line = [&](const std::vector<std::string>& args, int rc, const std::string& says) {
    const RunResult r = run(args);
    EXPECT_EQ(r.rc, rc) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
  };
  one_line({"bench", "--out", out.string()}, 2, "bench needs --suite FILE, --suite default or --suite faults");
  one_line({"bench", "--suite", kTiny.string(), "--jobs", "0"}, 2, "--jobs '0' must be a whole number");
  one_line({"bench", "--suite", kTiny.string(), "--shard", "3/2", "--out", out.string()}, 2, "1 <= k <= n");
  one_line({"bench", "--suite", kTiny.string(), "--shard", "a/b", "--out", out.string()}, 2, "must be k/n, e.g. 1/4");
  one_line({"simulate", "--set", "table.mass_kg", "--out", out.string()}, 2, "--set 'table.mass_kg' must have the form key=value");
  one_line({"simulate", "--suite", "default"}, 2, "belong to 'bench'");
  one_line({"bench", "--suite", (dir_ / "none.toml").string(), "--out", out.string()}, 1, "cannot read the file");
  {
    std::ofstream f(dir_ / "bad.toml");
    f << "[axes]\ncompensators = [{ label = \"a\", name = \"ffc\", cutof_hz = 10 }]\n";
  }
  one_line({"bench", "--suite", (dir_ / "bad.toml").string(), "--out", out.string()}, 1, "suite run 0");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace shakearray
