// 05: your lab as the plant: a table under its own controller and a two-mode specimen,
// identified from one recorded run, become the plant; a held-out run replayed through the
// identified lab (validate) reproduces what the lab measured; then drive iteration runs on it.
//
// The lab is synthetic (identify/synthetic.hpp, SyntheticLab::truth_sets(): a transfer table
// with a 14 Hz pair, a 45 Hz pole and a 6.5 ms delay, a 3.1 and 9.4 Hz specimen), recorded
// as a lab's CSV export with noise (40 dB); the held-out run has another reference and no
// noise. Checks: the identified table's pair is within 2 % of 14 Hz and its delay within
// 0.2 ms; the held-out table displacement and both floors within 2 % NRMSE; and drive
// iteration on the identified lab brings El Centro's J2 below 5 %. (No Python twin: the
// synthetic lab is a C++ generator.)
#include <stdlib.h>  // mkdtemp

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/runs/identify_run.hpp"
#include "shakearray/experiments/runs/iterate_run.hpp"
#include "shakearray/experiments/runs/validate_run.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace sa = shakearray;
namespace fs = std::filesystem;

namespace {
// The CSV's channel map ([identify] data, time and channels), and one fit of it.
sa::Config lab_map(const fs::path& csv) {
  sa::Config c;
  c.merge_text("[identify]\ndata = \"" + csv.string() + "\"\ntime = \"time\"\nsegment_s = 8.0\n" +
                   "[identify.channels.xref]\nrole = \"reference\"\nunit = \"m\"\n"
                   "[identify.channels.x]\nrole = \"displacement\"\nunit = \"m\"\n"
                   "[identify.channels.a]\nrole = \"acceleration\"\nunit = \"m/s2\"\n"
                   "[identify.channels.floor1]\nrole = \"acceleration\"\nunit = \"m/s2\"\n"
                   "[identify.channels.floor2]\nrole = \"acceleration\"\nunit = \"m/s2\"\n",
               "lab map");
  return c;
}
}  // namespace

int main() {
  std::string folder = (fs::temp_directory_path() / "shakearray_example_05_XXXXXX").string();
  if (!mkdtemp(folder.data())) return std::puts("example 05: FAILED (no temporary folder)"), 1;
  const fs::path dir(folder);
  sa::identify::SyntheticLab lab;
  lab.duration_s = 120.0;
  sa::identify::write_lab_csv(dir / "run1.csv", sa::identify::synthetic_lab_record(lab));
  lab.duration_s = 60.0, lab.seed = 99, lab.snr_db = 300.0;  // held out: another reference, no noise
  sa::identify::write_lab_csv(dir / "run2.csv", sa::identify::synthetic_lab_record(lab));

  // 1. The table's tracking (reference to displacement) and the specimen's modes (table
  //    acceleration to the floors), each fit.toml a configuration fragment.
  sa::Config table = lab_map(dir / "run1.csv");
  for (const char* s : {"identify.kind=\"transfer\"", "identify.domain=\"frequency\"", "identify.input=\"xref\"",
                        "identify.outputs=[\"x\"]", "identify.poles=3", "identify.band_hz=[0.5, 40.0]"})
    table.set(s);
  const sa::IdentifyRun t = sa::run_identify(table);
  sa::Config specimen = lab_map(dir / "run1.csv");
  for (const char* s : {"identify.kind=\"specimen_modal\"", "identify.domain=\"time\"", "identify.hold=\"foh\"",
                        "identify.input=\"a\"", "identify.outputs=[\"floor1\", \"floor2\"]", "identify.modes=2",
                        "identify.band_hz=[1.5, 30.0]"})
    specimen.set(s);
  const sa::IdentifyRun m = sa::run_identify(specimen);
  const nlohmann::json tj = sa::fit_json(t);
  double pair_hz = 0.0;
  for (const auto& p : tj["poles"])
    if (p.contains("damping_ratio") && p["damping_ratio"].get<double>() < 1.0) pair_hz = p["frequency_hz"];
  std::printf("table: pair %.2f Hz (truth 14), delay %.2f ms (6.5)\n", pair_hz, 1e3 * tj["delay_s"].get<double>());

  // 2. The identified lab as the plant: the map, the two fits, and the held-out record.
  sa::Config identified = lab_map(dir / "run1.csv");
  identified.merge_text(sa::fit_toml(t), "table fit");
  identified.merge_text(sa::fit_toml(m), "specimen fit");
  identified.merge_text("[array]\ntables = 1\n[validate]\nrecords = [\"" + (dir / "run2.csv").string() +
                            "\"]\nreference = \"xref\"\ncompare = [\"x\", \"floor1\", \"floor2\"]\n",
                        "validate");
  const sa::ValidationRun v = sa::run_validation(identified);
  bool ok = std::abs(pair_hz / 14.0 - 1.0) < 0.02 && std::abs(tj["delay_s"].get<double>() - 6.5e-3) < 0.2e-3;
  for (const sa::ValidationChannel& c : v.records.at(0).channels) {
    std::printf("held-out %s: NRMSE %.3f %%, fit %.2f %%\n", c.channel.c_str(), c.nrmse_percent, c.fit_percent);
    ok = ok && c.nrmse_percent < 2.0;
  }

  // 3. Use it: drive iteration for El Centro on the identified lab (FFC and the other
  //    model-based compensators need the hydraulic table's parameters, which a black-box
  //    table has not).
  identified.set("iterate.online=\"\"");
  const sa::IterateRun it = sa::run_drive_iteration(identified);
  const auto& steps = it.result.steps;
  const double before = sa::worst_acceleration_nrms_percent(steps.front().metrics),
               after = sa::worst_acceleration_nrms_percent(steps.at(static_cast<std::size_t>(it.result.best_iteration)).metrics);
  std::printf("drive iteration on the identified lab: J2 %.2f %% -> %.2f %%\n", before, after);
  ok = ok && it.ok() && after < 5.0;
  fs::remove_all(dir);
  std::printf("example 05: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
