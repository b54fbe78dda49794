// 08: a benchmark suite from a program: three compensators over a grid of sensor errors
// (alpha on the accelerometer, gamma on the force), run in parallel into a folder, its
// summary.md with the J2 heatmap drawn, and the results read back by column.
//
// On the built-in default (El Centro at a tenth, the Section 4 specimen); TVC alone reads no
// sensor that alpha or gamma scale, so its 16 rows are one run. Checks: every row ran, heatmap_j2.png was drawn, and FFC tracks better than TVC alone at
// alpha = gamma = 0. (Python twin: 08_suite_heatmap.py; `shakearray bench --suite FILE` runs
// the same TOML.)
#include <stdlib.h>  // mkdtemp

#include <cstdio>
#include <filesystem>
#include <string>

#include "shakearray/experiments/output/output.hpp"
#include "shakearray/experiments/suite/suite.hpp"
#include "shakearray/experiments/suite/suite_report.hpp"

namespace sa = shakearray;
namespace fs = std::filesystem;

int main() {
  const std::string suite = R"(
[suite]
name = "errors_grid"
[axes]
compensators = [{ label = "tvc", name = "none" }, { label = "ffc", name = "ffc" }, { label = "rfc", name = "rfc" }]
alpha_pct = [0, 5, 10, 15]
gamma_pct = [0, 5, 10, 15]
[[study]]
name = "errors"
vary = ["compensators", "alpha_pct", "gamma_pct"]
)";
  std::string folder = (fs::temp_directory_path() / "shakearray_example_08_XXXXXX").string();
  if (!mkdtemp(folder.data())) return std::puts("example 08: FAILED (no temporary folder)"), 1;
  const fs::path out = fs::path(folder) / "bench";
  const sa::SuiteSpec spec = sa::SuiteSpec::parse(suite, "example 08", fs::current_path());
  const sa::SuiteOutcome o = sa::run_suite(spec, suite, out, {});
  sa::write_suite_report(out, spec.name, /*plots=*/true);
  std::printf("%zu runs (%zu the same run as another row) in %.1f s\n", o.runs, o.shared, o.elapsed_s);

  // results.csv by column: J2 of each compensator with exact sensors
  const sa::SuiteTable t = sa::read_suite_table(sa::read_text(out / "results.csv"));
  const auto col = [&](const char* name) { return static_cast<std::size_t>(t.column(name)); };
  double j2_tvc = 0.0, j2_ffc = 0.0;
  for (const auto& r : t.rows) {
    if (r[col("alpha_pct")] != "0" || r[col("gamma_pct")] != "0") continue;
    std::printf("  %-4s alpha = gamma = 0: J2 %s %%\n", r[col("compensator")].c_str(), r[col("j2_nrms_pct")].c_str());
    if (r[col("compensator")] == "tvc") j2_tvc = std::stod(r[col("j2_nrms_pct")]);
    if (r[col("compensator")] == "ffc") j2_ffc = std::stod(r[col("j2_nrms_pct")]);
  }
  const bool ok = o.complete && t.rows.size() == 48 && fs::file_size(out / "heatmap_j2.png") > 10000 && j2_ffc < j2_tvc;
  fs::remove_all(folder);
  std::printf("example 08: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
