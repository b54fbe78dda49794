#pragma once
// The report of a complete benchmark suite (suite.hpp): summary.md, the compensators
// ranked on each metric by their median and worst case, with their unstable and failed
// counts, over every run and per study; heatmaps (alpha x gamma per compensator) and box
// plots per compensator (tools/suite_figures.py).
//
// A metric's median and worst case are over the runs that completed (status ok or
// saturated) and have a value (the frequency metrics: LTI and stable loops). "Worst" is
// the largest value, except for the bandwidth and the least damping ratio, where it is the
// smallest and the ranking is from the largest median down.

#include <filesystem>
#include <string>
#include <vector>

#include "shakearray/experiments/suite/suite.hpp"

namespace shakearray {

/// summary.md's text for a suite's table; `figures` are the PNG names to show.
[[nodiscard]] std::string suite_summary_markdown(const SuiteTable& table, const std::string& suite_name,
                                                 const std::vector<std::string>& figures);

/// Writes DIR/summary.md and, with `plots`, the figures (DIR/heatmap_*.png, DIR/box_*.png)
/// from DIR/results.csv; each file is written whole or not at all.
void write_suite_report(const std::filesystem::path& dir, const std::string& suite_name, bool plots);

}  // namespace shakearray
