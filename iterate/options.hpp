#pragma once
// The [iterate] section of a configuration, owned by this layer and described once, by
// IterateOptions::table() (name, unit, limits, help). Its keys and defaults are also in
// configs/default.toml, the commented file users copy from; a test holds the two equal.

#include <cstdint>
#include <string>

#include "shakearray/core/config.hpp"
#include "shakearray/core/param_table.hpp"

namespace shakearray::iterate {

struct IterateOptions {
  // 1. The identification run (band-limited noise on every table at once).
  double identification_level = 1.0;  // noise RMS / the target acceleration's RMS
  double identification_s = 120.0;
  double identification_lo_hz = 0.1, identification_hi_hz = 100.0;
  double segment_s = 8.0;  // Welch segments
  double discard_s = 4.0;  // start of the noise run left out
  std::uint64_t seed = 20261215;
  bool sensor_noise = true;
  bool sensor_correction = true;  // the model's sensor dynamics divided out of the measured accelerations
  // 2. The iteration.
  std::string mode = "full";  // full: the N x N matrix; diagonal: each table on its own H_ii
  double beta = 0.8;
  int max_iterations = 5;
  double target_nrms_pct = 1.0;
  double divergence_growth = 0.1;
  double band_lo_hz = 0.2, band_hi_hz = 40.0;
  double regularization = 1e-3;
  double coherence_min = 0.5;
  double max_condition = 1000.0;
  std::string online = "aic";  // the online inverse reported beside it ("" for none)
  int online_passes = 3;

  [[nodiscard]] bool diagonal() const noexcept { return mode == "diagonal"; }
  [[nodiscard]] static const ParamTable<IterateOptions>& table();
  /// What the table cannot say alone (the discarded start leaves a segment); throws
  /// std::invalid_argument naming the key.
  void validate() const;
};

/// [iterate], read and checked. Throws ConfigError naming the key.
[[nodiscard]] IterateOptions read_iterate_options(const Config& config);

}  // namespace shakearray::iterate
