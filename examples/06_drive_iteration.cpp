// 06: drive iteration from a program: the default dual tables with the 12000 kg specimen on
// El Centro, the 2 x 2 matrix measured from a noise run with sensor noise, the full
// iteration against the diagonal one, and the best drive played back by a second run.
// Checks: the full iteration tracks within 5 % (J2) on both tables, the diagonal one does
// worse, and the played-back drive gives the iteration's best run again.
#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include "shakearray/experiments/runs/iterate_report.hpp"
#include "shakearray/experiments/runs/iterate_run.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace sa = shakearray;

namespace {
double worst_j2(const sa::RunMetrics& m) { return sa::worst_acceleration_nrms_percent(m); }
}  // namespace

int main() {
  sa::Config full;
  full.set("iterate.online=\"\"");  // the online inverse is reported by `shakearray iterate`
  sa::Config diagonal = full;
  diagonal.set("iterate.mode=\"diagonal\"");
  const sa::IterateRun f = sa::run_drive_iteration(full), d = sa::run_drive_iteration(diagonal);
  if (!f.ok() || !d.ok()) {
    std::printf("example 06: FAILED (%s%s)\n", f.result.message.c_str(), d.result.message.c_str());
    return 1;
  }
  const double jf = worst_j2(f.result.steps[static_cast<std::size_t>(f.result.best_iteration)].metrics);
  const double jd = worst_j2(d.result.steps[static_cast<std::size_t>(d.result.best_iteration)].metrics);
  std::printf("TVC alone: worst J2 %.2f %%; full matrix, run %d: %.2f %%; diagonal, run %d: %.2f %%\n",
              worst_j2(f.result.steps[0].metrics), f.result.best_iteration, jf, d.result.best_iteration, jd);
  // The drive written and played back, as `simulate --set simulate.drive=...` does.
  // In a folder of its own (mkdtemp), removed after.
  std::string folder = (std::filesystem::temp_directory_path() / "shakearray_example_06_XXXXXX").string();
  if (mkdtemp(folder.data()) == nullptr) {
    std::printf("example 06: FAILED (no temporary folder)\n");
    return 1;
  }
  const std::filesystem::path file = std::filesystem::path(folder) / "drive.csv";
  sa::write_drive_csv(file, f.result.best_drive, f.fs_hz);
  sa::Config play;
  play.set("simulate.drive=\"" + file.string() + "\"");
  const double jp = worst_j2(sa::run_simulation(play).metrics);
  std::filesystem::remove_all(folder);
  std::printf("played back: worst J2 %.2f %%\n", jp);
  const bool ok = jf < 5.0 && jd > jf && jp == jf;
  std::printf("%s\n", ok ? "example 06: ok" : "example 06: FAILED");
  return ok ? 0 : 1;
}
