#pragma once
// Writing the seed paper's reproduction (paper.hpp computes it): report.md, its figures
// (PNG, through tools/) and the CSV data of every figure, into a staged output folder.

#include <nlohmann/json.hpp>
#include <string>

#include "shakearray/experiments/output/output.hpp"
#include "shakearray/experiments/paper/paper.hpp"

namespace shakearray::paper {

/// Each returns its section's Markdown and writes its CSVs (and PNGs if `plots`).
[[nodiscard]] std::string write_model(const ModelSummary& s);
[[nodiscard]] std::string write_section2(const Section2& s2, const StagedOutput& out, bool plots);
[[nodiscard]] std::string write_time_section(const TimeSection& ts, const StagedOutput& out, bool plots);
/// `calibrated`: the calibrated TVC's headline, for the headline table's second column.
[[nodiscard]] std::string write_compensation_section(const CompensationSection& cs, const TimeSection& tvc,
                                                     const StagedOutput& out, bool plots,
                                                     const Headline* calibrated = nullptr);
/// The calibrated TVC beside the designed one (`designed` the paper's own sections).
[[nodiscard]] std::string write_calibrated_section(const CalibratedSection& cal, const Paper& designed,
                                                   const StagedOutput& out, bool plots);
[[nodiscard]] std::string write_online_section(const OnlineSection& os, const StagedOutput& out, bool plots);

/// The short headline table, paper beside ours (designed TVC, and calibrated TVC if given):
/// in report.md, and in README.md (a test holds the README's copy equal to this).
[[nodiscard]] std::string headline_markdown(const Headline& designed, const Headline* calibrated = nullptr);

/// report.md with every section, and config.json.
void write_paper(const Paper& paper, const nlohmann::json& config_json, const StagedOutput& out, bool plots);

}  // namespace shakearray::paper
