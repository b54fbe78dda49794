#pragma once
// Synthetic lab records with known truth, for tests, benchmarks and trying the fits: made
// by the library's own plant (plant.hpp, discretized by core's zero-order hold,
// state_space.hpp) and by physical-coordinate models, independent of the fits' templated
// models, their discretization and their exponential. Every generator is seeded.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/identify/lab_data.hpp"

namespace shakearray::identify {

struct SyntheticTable {
  double fs_hz = 4096.0;   // the loop's (and the drive's) clock
  double duration_s = 20.0;
  double band_lo_hz = 0.3, band_hi_hz = 400.0;  // the drive's band
  double drive_rms = 0.05;
  double snr_db = 30.0;    // noise on every recorded channel (RMS ratio), seeded
  std::uint64_t seed = 7;
  double record_fs_hz = 0.0;  // != 0: the record resampled to this rate (a rate mismatch)
};

/// A bare table (the configuration's table 1) driven open-loop by band-limited noise:
/// channels drive [1], displacement [m], acceleration [m/s^2], delta_p [Pa], all measured
/// through the sensor (plant.hpp), with noise.
[[nodiscard]] LabRecord synthetic_table_record(const Config& config, const SyntheticTable& s);

/// The table synthetic_table_record simulates: the configuration's table 1, bare.
[[nodiscard]] TableParams synthetic_table_truth(const Config& config);

/// Starting values 10 to 30 % off a table, as the tests and the benchmark start their fits:
/// mass x1.2, beta x0.8, K_c x1.3, k_q x0.9, the valve's frequency x1.1 and damping x0.85,
/// and with `sensor` the sensors' frequency x1.1 and damping x0.9.
[[nodiscard]] TableParams perturbed_table(const TableParams& truth, bool sensor);


/// A 3-storey shear specimen on a table (masses, storey stiffnesses, modal damping ratios
/// below), in physical coordinates: M z'' + C z' + K z = -M 1 a_b, absolute accelerations
/// a_b + z''. The base acceleration is band-limited noise; ZOH at fs.
struct SyntheticSpecimen {
  double fs_hz = 1024.0;
  double duration_s = 120.0;
  double band_lo_hz = 0.5, band_hi_hz = 60.0;
  double snr_db = 30.0;
  std::uint64_t seed = 11;
  double masses_kg[3] = {2000.0, 2000.0, 1500.0};
  double stiffness_n_per_m[3] = {8.0e6, 6.0e6, 4.0e6};
  double damping[3] = {0.02, 0.03, 0.04};
  int storeys = 3;  // 1 to 3: the first storeys of the above (and as many modes)
};
struct SpecimenTruth {
  std::vector<double> frequency_hz, damping_ratio;  // by frequency
};
/// Channels: base, floor1 ... floor<storeys> (acceleration, m/s^2).
[[nodiscard]] LabRecord synthetic_specimen_record(const SyntheticSpecimen& s, SpecimenTruth* truth);


/// K w^2 / (s^2 + 2 z w s + w^2) prod_i w_i / (s + w_i) e^{-s tau} (the pair only if
/// `pole_pair`), tau whole samples, ZOH at fs, from a band-limited command (role reference)
/// to a response (acceleration).
struct SyntheticTransfer {
  double fs_hz = 1024.0, duration_s = 60.0;
  double band_lo_hz = 0.5, band_hi_hz = 200.0;
  double gain = 2.0, frequency_hz = 20.0, damping_ratio = 0.5;
  bool pole_pair = true;
  std::vector<double> real_poles_hz;  // w_i / 2 pi
  int delay_samples = 5;
  double snr_db = 30.0;
  std::uint64_t seed = 5;
};
[[nodiscard]] LabRecord synthetic_transfer_record(const SyntheticTransfer& s);

/// A table in a displacement loop, as TVC's displacement term closes one: the drive
/// u = kp (r - y_m) + kff r; the plant K w^2 / (s^2 + 2 z w s + w^2) e^{-s tau} (tau whole
/// samples, ZOH at fs) from u to the displacement y; the measured y_m = y + n, with sensor
/// noise n of noise_rms times r's RMS, coloured as a sensor's conditioning colours it
/// (white noise through a first-order low pass at noise_corner_hz), fed back. (Output
/// error stays consistent in a loop with white noise, whose sample k is in no earlier
/// drive; coloured noise correlates with the drives before it.) r: band-limited noise.
/// Channels: r (reference, m), u (drive, 1), y (displacement, m: y_m).
struct SyntheticClosedLoop {
  double fs_hz = 1024.0, duration_s = 60.0;
  double band_lo_hz = 0.5, band_hi_hz = 40.0;
  double gain = 1.0, frequency_hz = 12.0, damping_ratio = 0.4;
  int delay_samples = 3;
  double kp = 1.5, kff = 0.0;
  double noise_rms = 0.3;
  double noise_corner_hz = 5.0;
  std::uint64_t seed = 9;
};
[[nodiscard]] LabRecord synthetic_closed_loop_record(const SyntheticClosedLoop& s);

/// A lab whose table runs under its own controller, with a two-mode specimen on it: the
/// truth is a configuration (truth_sets, on the built-in default) of a transfer table (a
/// 14 Hz pair, a 45 Hz real pole, a 6.5 ms delay) and a modal specimen (3.1 Hz and 9.4 Hz,
/// its two floors), run by the library's own time view at fs from band-limited noise in
/// displacement, flat to 8 Hz and falling as 1/f^2 above. Channels, each with seeded noise at snr_db: xref (role
/// reference, m), x (displacement, m), a (acceleration), floor1, floor2 (acceleration).
struct SyntheticLab {
  double fs_hz = 1024.0, duration_s = 60.0;
  double band_lo_hz = 0.3, band_hi_hz = 45.0;
  double reference_rms_m = 0.002;
  double snr_db = 40.0;
  std::uint64_t seed = 21;
  [[nodiscard]] static std::vector<std::string> truth_sets();
};
[[nodiscard]] LabRecord synthetic_lab_record(const SyntheticLab& s);

/// A record as a lab's CSV export: a `time` column (seconds, %.9g), then each channel by its
/// name in SI (%.12g), one row per sample. std::runtime_error naming the file if it cannot be
/// written.
void write_lab_csv(const std::filesystem::path& path, const LabRecord& record);

}  // namespace shakearray::identify
