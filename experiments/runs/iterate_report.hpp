#pragma once
// What `shakearray iterate` writes of an IterateRun (iterate_run.hpp) into a folder:
//   iterations.csv   one row per run and table: iteration, table, nrms_error_pct (J2),
//                    peak_error_pct (J3), delay_ms (J1), sync_error_pct, peak_drive, then
//                    fas_error_pct, displacement_nrms_pct and measured_band_nrms_pct (the
//                    error the iteration decides on); iteration 0 is the run before any
//                    correction, a failed run's row has its status
//   drive.csv        the best run's drive per table (t_s, then drive_acceleration_m_s2,
//                    drive_velocity_m_s, drive_displacement_m per table), every sample, in
//                    shortest round-trip form so that `simulate --set simulate.drive=...`
//                    plays back exactly that drive
//   matrix.csv       the measured matrix: f_hz, H{i}{j}_re, H{i}{j}_im, coherence{i}, over
//                    the identification noise's band
//   iterate.json     how it stopped, the best run, the matrix's conditioning, per-run
//                    errors, the online inverse's metrics
//   report.md        the tables and figures (error against iteration, drive and response
//                    per run, the matrix's magnitude and coherence)
// config.json is the caller's.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "shakearray/experiments/runs/iterate_run.hpp"

namespace shakearray {

[[nodiscard]] nlohmann::json iterate_json(const IterateRun& run);
void write_drive_csv(const std::filesystem::path& path, const iterate::Drive& drive, double fs_hz);
void write_iterate_outputs(const IterateRun& run, const std::filesystem::path& dir, bool plots);
/// The worst synchronization error (acceleration, %) of the pairs table i is in.
[[nodiscard]] double table_sync_percent(const RunMetrics& m, int table);

}  // namespace shakearray
