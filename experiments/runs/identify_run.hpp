#pragma once
// `shakearray identify`: the [identify] section of a configuration, run (computing), and
// its results written (fit.json, fit.toml, report.md with figures).
//
// fit.toml is a configuration fragment that every subcommand takes with --config: each
// kind's model_fragment (identify/kinds.hpp says what the built-ins write).
// A fit that did not converge is written with "converged": false and a warning at the top
// of the report and of fit.toml; `identify` writes it to DIR.failed and exits 3.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "shakearray/core/config.hpp"
#include "shakearray/identify/identify.hpp"

namespace shakearray {

struct IdentifyRun {
  identify::LabDataSpec data;
  identify::LabRecord record;  // the channels read (SI)
  identify::FitResult fit;
};

/// Reads the record and fits it. Throws ConfigError / identify::LabDataError with a
/// one-line message naming the key, the channel or the sample.
[[nodiscard]] IdentifyRun run_identify(const Config& config);

[[nodiscard]] nlohmann::json fit_json(const IdentifyRun& run);
[[nodiscard]] std::string fit_toml(const IdentifyRun& run);
/// report.md, and with `plots` its figures, into `dir` (a staging folder).
void write_identify_report(const IdentifyRun& run, const std::filesystem::path& dir, bool plots);

}  // namespace shakearray
