#pragma once
// Synthetic lab records with known truth, made by the library's own plant (plant.hpp,
// discretized by core's zero-order hold, state_space.hpp): independent of the fit's
// templated model, its own discretization and its own exponential.

#include <cstdint>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/identify/lab_data.hpp"

namespace shakearray::testing {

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
[[nodiscard]] identify::LabRecord synthetic_table_record(const Config& config, const SyntheticTable& s);

}  // namespace shakearray::testing
