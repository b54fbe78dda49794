#pragma once
// What `shakearray tune` writes of a TuneRun (tune_run.hpp) into a folder:
//   tuned.toml      the tuned values as a config fragment ([tvc] gains, [compensator] keys)
//                   that every subcommand accepts (--config tuned.toml)
//   tune.json       algorithm, evaluations, objective_initial, objective_final, stopped,
//                   feasible, constraints {name, value, limit, bound, satisfied, enforced},
//                   parameters {name, unit, initial, final, lower, upper, log_scale},
//                   trajectory {evaluation, objective, best, feasible}, the measures at
//                   the start and the optimum, and validation (one entry per case);
//                   a value that is not finite (no crossover: an infinite margin) is null
//   trajectory.csv  evaluation, objective, best
//   report.md       the tables, with the convergence, Bode and tracking figures
// config.json is the caller's.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "shakearray/experiments/runs/tune_run.hpp"

namespace shakearray {

[[nodiscard]] nlohmann::json tune_json(const TuneRun& run);
void write_tune_outputs(const TuneRun& run, const std::filesystem::path& dir, bool plots);

}  // namespace shakearray
