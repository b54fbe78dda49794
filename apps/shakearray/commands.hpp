#pragma once
// The subcommands of the `shakearray` tool (../shared/DESIGN.md, "The command-line tool"):
//   shakearray SUBCOMMAND [--config FILE] [--set key=value ...] --out DIR

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"

namespace shakearray::app {

struct CommandLine {
  std::string subcommand;
  std::optional<std::filesystem::path> config_file;
  std::vector<std::string> sets;
  std::filesystem::path out;
  std::optional<std::filesystem::path> export_state_space;  // freq only
  bool plots = true;
  // bench only
  std::string suite;               // --suite FILE or "default"
  int jobs = 0;                    // --jobs N (0: every core)
  std::string shard;               // --shard k/n
  std::vector<std::string> operands;  // after the subcommand: "merge" and its folders
};

/// Where a run that did not finish well (diverged, tripped, did not converge) writes what
/// it has: DIR.failed beside DIR ("out/" is "out"), so that an earlier result in DIR stays.
[[nodiscard]] inline std::filesystem::path failed_target(const std::filesystem::path& out) {
  std::filesystem::path failed = out;
  if (failed.filename().empty()) failed = failed.parent_path();
  failed += ".failed";
  return failed;
}

/// Built-in default, then --config, then every --set in order.
[[nodiscard]] Config load_config(const CommandLine& cl);

int run_freq(const CommandLine& cl);
int run_paper(const CommandLine& cl);
int run_simulate(const CommandLine& cl);
int run_identify(const CommandLine& cl);
int run_iterate(const CommandLine& cl);
int run_tune(const CommandLine& cl);
int run_bench(const CommandLine& cl);

}  // namespace shakearray::app
