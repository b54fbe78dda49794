// Compensator plugins (experiments/runs/plugins.hpp): example 02 and the tests' plugins
// (tests/plugins/, built with shakearray_add_compensator_plugin as a user builds one) loaded by the CLI
// through --plugin, [plugins] load and SHAKEARRAY_PLUGIN_PATH, and every way a plugin is
// refused.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_fixture.hpp"

namespace shakearray {
namespace {

const fs::path kPlugins = SHAKEARRAY_TEST_PLUGIN_DIR;
const fs::path kLead = SHAKEARRAY_LEAD_PLUGIN;  // examples/02_lead_plugin.cpp

// The file's SHA-256 by coreutils, independently of the tool's OpenSSL.
std::string sha256sum(const fs::path& file, const fs::path& scratch) {
  const fs::path out = scratch / "sha.txt";
  EXPECT_EQ(std::system(("sha256sum " + quote(file.string()) + " > " + quote(out.string())).c_str()), 0);
  return slurp(out).substr(0, 64);
}

class Plugins : public Cli {};

TEST_F(Plugins, APluginsCompensatorRunsInSimulateAndFreqAndConfigJsonSaysWhatCodeMadeIt) {
  const RunResult none = run({"simulate", "--no-plots", "--set", "simulate.time_scale=0.25", "--out",
                              (dir_ / "none").string()});
  ASSERT_EQ(none.rc, 0) << none.err;
  const RunResult r = run({"simulate", "--no-plots", "--plugin", kLead.string(), "--set", "simulate.time_scale=0.25",
                           "--set", "compensator.name=lead", "--out", (dir_ / "lead").string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto cfg = nlohmann::json::parse(slurp(dir_ / "lead" / "config.json"));
  ASSERT_EQ(cfg["plugins"].size(), 1u);
  EXPECT_EQ(cfg["plugins"][0]["path"], fs::canonical(kLead).string());
  EXPECT_EQ(cfg["plugins"][0]["sha256"], sha256sum(kLead, dir_));
  EXPECT_EQ(cfg["plugins"][0]["compensators"], nlohmann::json::array({"lead"}));
  EXPECT_EQ(cfg["compensator"]["zero_hz"], 30.0);  // its parameters resolved as a built-in's are
  const auto m0 = nlohmann::json::parse(slurp(dir_ / "none" / "metrics.json"));
  const auto m1 = nlohmann::json::parse(slurp(dir_ / "lead" / "metrics.json"));
  EXPECT_NE(m0["tables"][0]["acceleration"]["nrms_error_percent_J2"], m1["tables"][0]["acceleration"]["nrms_error_percent_J2"]);
  EXPECT_FALSE(nlohmann::json::parse(slurp(dir_ / "none" / "config.json")).contains("plugins"));
  // An LTI plugin compensator has its frequency view.
  const RunResult f = run({"freq", "--no-plots", "--plugin", kLead.string(), "--set", "compensator.name=lead", "--set",
                           "freq.points=5", "--out", (dir_ / "freq").string()});
  ASSERT_EQ(f.rc, 0) << f.err;
  const RunResult list = run({"compensators", "--plugin", kLead.string()});
  EXPECT_NE(list.out.find("lead"), std::string::npos) << list.out;
}

TEST_F(Plugins, PluginsLoadFromTheConfigurationBesideItAndFromThePluginPath) {
  fs::create_directories(dir_ / "lab" / "plugins");
  fs::copy_file(kLead, dir_ / "lab" / "plugins" / "lead.so");
  std::ofstream(dir_ / "lab" / "mine.toml") << "[plugins]\nload = [\"plugins/lead.so\"]\n[compensator]\nname = \"lead\"\n";
  const RunResult r = run({"simulate", "--no-plots", "--config", (dir_ / "lab" / "mine.toml").string(), "--set",
                           "simulate.time_scale=0.25", "--out", (dir_ / "a").string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "a" / "config.json"))["plugins"][0]["path"],
            fs::canonical(dir_ / "lab" / "plugins" / "lead.so").string());
  // A folder on SHAKEARRAY_PLUGIN_PATH gives its .so files; an empty entry is no folder.
  ::setenv("SHAKEARRAY_PLUGIN_PATH", (":" + (dir_ / "lab" / "plugins").string() + ":").c_str(), 1);
  const RunResult e = run({"simulate", "--no-plots", "--set", "simulate.time_scale=0.25", "--set", "compensator.name=lead",
                           "--out", (dir_ / "b").string()});
  ::setenv("SHAKEARRAY_PLUGIN_PATH", (dir_ / "nowhere").string().c_str(), 1);
  const RunResult missing = run({"compensators"});
  ::unsetenv("SHAKEARRAY_PLUGIN_PATH");
  ASSERT_EQ(e.rc, 0) << e.err;
  EXPECT_EQ(slurp(dir_ / "a" / "time_history.csv"), slurp(dir_ / "b" / "time_history.csv"));
  EXPECT_EQ(missing.rc, 1);
  EXPECT_NE(missing.err.find("SHAKEARRAY_PLUGIN_PATH names"), std::string::npos) << missing.err;
  // A suite's configuration names it for every run (and every shard's process).
  std::ofstream(dir_ / "lab" / "suite.toml") << "[suite]\nname = \"p\"\nconfig = \"mine.toml\"\n"
                                                "set = [\"simulate.time_scale=0.1\"]\n"
                                                "[axes]\ncompensators = [{ name = \"none\" }, { name = \"lead\" }]\n";
  const RunResult s = run({"bench", "--no-plots", "--suite", (dir_ / "lab" / "suite.toml").string(), "--out",
                           (dir_ / "suite").string()});
  ASSERT_EQ(s.rc, 0) << s.err;
  EXPECT_NE(slurp(dir_ / "suite" / "results.csv").find(",lead,"), std::string::npos);
  // Without a plugin the name is unknown.
  expect_refused({"simulate", "--no-plots", "--set", "compensator.name=lead", "--out", (dir_ / "c").string()},
                 "unknown compensator 'lead'", dir_ / "c");
}

TEST_F(Plugins, ABadPluginIsRefusedInOneLineNamingIt) {
  const auto refused = [&](const fs::path& plugin, const std::string& words) {
    SCOPED_TRACE(plugin.string());
    expect_refused({"simulate", "--no-plots", "--plugin", plugin.string(), "--out", (dir_ / "x").string()},
                   words, dir_ / "x");
    const RunResult r = run({"compensators", "--plugin", plugin.string()});
    EXPECT_NE(r.err.find("plugin '" + plugin.string() + "'"), std::string::npos) << r.err;
  };
  std::ofstream(dir_ / "text.so") << "not a library\n";
  refused(dir_ / "text.so", "cannot be loaded as a shared library");
  refused(kPlugins / "test_plugin_none.so", "is not a ShakeArray plugin (it has no shakearray_plugin_info");
  refused(kPlugins / "test_plugin_foreign.so", "was built against ShakeArray 0.0.1, but this is ShakeArray ");
  refused(kPlugins / "test_plugin_clash.so", "registers compensator 'ffc', a name a built-in already has");
  refused(kPlugins / "test_plugin_throwing.so",
          "failed while registering its compensators: the lab's licence file is missing");
  refused(dir_ / "missing.so", "does not exist");
  refused(dir_, "is not a regular file");
  std::ofstream(dir_ / "mine.py") << "import shakearray\n";
  refused(dir_ / "mine.py", "python3 -m shakearray");
  // The same plugin twice is loaded once; a second plugin with its names is refused.
  fs::copy_file(kLead, dir_ / "again.so");
  const RunResult twice = run({"compensators", "--plugin", kLead.string(), "--plugin", kLead.string()});
  EXPECT_EQ(twice.rc, 0) << twice.err;
  const RunResult copy = run({"compensators", "--plugin", kLead.string(), "--plugin", (dir_ / "again.so").string()});
  EXPECT_EQ(copy.rc, 1);
  EXPECT_NE(copy.err.find("registers compensator 'lead', a name plugin '" + fs::canonical(kLead).string() +
                          "' already has"),
            std::string::npos)
      << copy.err;
}

TEST_F(Plugins, ABenchOfAPluginsCompensatorIsTheSameInTwoJobsAndInTwoMergedShards) {
  std::ofstream(dir_ / "suite.toml") << "[suite]\nname = \"p\"\nset = [\"simulate.time_scale=0.1\"]\n"
                                        "[axes]\ncompensators = [{ name = \"none\" }, { name = \"lead\" }, "
                                        "{ label = \"lead_wide\", name = \"lead\", pole_hz = 60.0 }]\n"
                                        "alpha_pct = [0, 10]\n";
  const auto bench = [&](const std::vector<std::string>& extra, const fs::path& out) {
    std::vector<std::string> a = {"bench", "--no-plots", "--plugin", kLead.string(), "--suite",
                                  (dir_ / "suite.toml").string(), "--out", out.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    const RunResult r = run(a);
    EXPECT_EQ(r.rc, 0) << r.err;
  };
  bench({"--jobs", "1"}, dir_ / "one");
  bench({"--jobs", "2"}, dir_ / "two");
  bench({"--jobs", "1", "--shard", "1/2"}, dir_ / "s1");
  bench({"--jobs", "1", "--shard", "2/2"}, dir_ / "s2");
  const RunResult m = run({"bench", "merge", (dir_ / "s1").string(), (dir_ / "s2").string(), "--no-plots", "--out",
                           (dir_ / "merged").string()});
  ASSERT_EQ(m.rc, 0) << m.err;
  const std::string one = slurp(dir_ / "one" / "results.csv");
  EXPECT_EQ(std::count(one.begin(), one.end(), '\n'), 1 + 6);
  EXPECT_NE(one.find(",lead_wide,"), std::string::npos);
  EXPECT_EQ(slurp(dir_ / "two" / "results.csv"), one);
  EXPECT_EQ(slurp(dir_ / "merged" / "results.csv"), one);
}

}  // namespace
}  // namespace shakearray
