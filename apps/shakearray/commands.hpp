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
};

/// Built-in default, then --config, then every --set in order.
[[nodiscard]] Config load_config(const CommandLine& cl);

int run_freq(const CommandLine& cl);
int run_paper(const CommandLine& cl);
int run_simulate(const CommandLine& cl);
int run_identify(const CommandLine& cl);

}  // namespace shakearray::app
