#pragma once
// The fixture of the command-line tests: a temporary folder per test, and the tool run in
// it with its exit code and both streams captured.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "temp_folder.hpp"

namespace shakearray {

namespace fs = std::filesystem;

inline std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct RunResult {
  int rc = -1;
  std::string out, err;
};

class Cli : public TempFolderTest {
 protected:
  Cli() : TempFolderTest("cli") {}

  /// `env`: "NAME=value" settings for this run alone.
  RunResult run(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) const {
    std::string cmd;
    for (const auto& e : env) cmd += quote(e) + " ";
    if (!env.empty()) cmd = "env " + cmd;
    cmd += quote(SHAKEARRAY_BIN);
    for (const auto& a : args) cmd += " " + quote(a);
    cmd += " > " + quote((dir_ / "stdout").string()) + " 2> " + quote((dir_ / "stderr").string());
    const int status = std::system(cmd.c_str());
    RunResult r;
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(dir_ / "stdout");
    r.err = slurp(dir_ / "stderr");
    return r;
  }

  // Nothing in dir_ but the captured streams and what the test put there itself.
  void expect_no_output_left(const fs::path& out) const {
    EXPECT_FALSE(fs::exists(out)) << out;
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }

  // Bad input: exit 1, one line on stderr holding `expected`, and nothing left at `out`.
  void expect_refused(const std::vector<std::string>& args, const std::string& expected, const fs::path& out) const {
    const RunResult r = run(args);
    EXPECT_EQ(r.rc, 1) << expected << ": " << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    expect_no_output_left(out);
  }
};

}  // namespace shakearray
