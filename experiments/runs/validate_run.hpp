#pragma once
// Lab records replayed through a configuration: `shakearray validate` (usually on a fitted
// plant, identify's fit.toml), and a recorded reference as simulate's input
// (simulate.record_format = "lab").
//
// A record is read as `identify` reads its data: [identify] format, time and
// sample_rate_hz, and the channel map [identify.channels.NAME] (column, role, unit, scale).
// The loop runs at the record's own rate. Its reference channel (role reference,
// displacement or acceleration) becomes every table's reference, sample for sample: a
// displacement as recorded, with its velocity and acceleration by central differences; an
// acceleration as recorded, with its velocity and displacement by the trapezoid rule from
// rest. The plant starts at rest at zero: a record whose reference does not start at rest
// starts with a step.
//
// Each compared channel is set beside the run's prediction of it: a displacement beside
// table 1's displacement, an acceleration beside table 1's acceleration, or beside the
// specimen's point of the same name (a modal specimen's floors), a force beside table 1's
// actuator force. Per channel:
//   NRMSE          100 ||y - yhat|| / ||y||
//   fit percent    100 (1 - ||y - yhat|| / ||y - mean(y)||), as MATLAB's compare
//   J1, J2, J3     of the prediction yhat against the measured y (core/metrics.hpp): delay
//                  by cross-correlation (> 0: the prediction lags), normalized RMS and
//                  peak errors.
// `validate` exits 3 when a channel's fit percent is below validate.min_fit_percent.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/time_history.hpp"
#include "shakearray/identify/lab_data.hpp"

namespace shakearray {

/// [validate].
struct ValidateOptions {
  std::vector<std::string> records;  // held-out record files
  std::string reference;             // the channel fed to the tables
  std::vector<std::string> compare;  // the channels compared with the prediction
  double min_fit_percent = 0.0;
  [[nodiscard]] static const ParamTable<ValidateOptions>& table();
  void validate() const;
};

/// The record `file` read with [identify]'s format, time, rate and channel map, the named
/// channels only. Throws identify::LabDataError or ConfigError naming what is wrong.
[[nodiscard]] identify::LabRecord read_lab_record(const Config& config, const std::filesystem::path& file,
                                                  const std::vector<std::string>& channels);

/// The channel `name` of `rec` as a table's reference at the record's rate (see the header).
/// Throws std::invalid_argument for a channel that is neither a displacement nor an
/// acceleration.
[[nodiscard]] Reference lab_reference(const identify::LabRecord& rec, const std::string& name);

/// The logged channel (time_history.hpp names) a measured channel is compared with.
[[nodiscard]] std::string predicted_channel(const identify::LabChannel& c, const ModelParams& model);

struct ValidationChannel {
  std::string channel, predicted, unit;
  double nrmse_percent = 0.0, fit_percent = 0.0;
  double j1_delay_ms = 0.0, j2_nrms_percent = 0.0, j3_peak_percent = 0.0;
};

struct ValidationRecord {
  std::string file;
  double fs_hz = 0.0;
  std::size_t samples = 0;
  std::string status;  // the run's (ok, saturated, ...)
  std::vector<ValidationChannel> channels;
  std::vector<std::vector<double>> measured, predicted;  // per compared channel
};

struct ValidationRun {
  std::vector<ValidationRecord> records;
  double min_fit_percent = 0.0;
  [[nodiscard]] double worst_fit_percent() const;
  [[nodiscard]] bool passed() const { return worst_fit_percent() >= min_fit_percent; }
};

/// Replays every record of [validate] through `config`. Throws ConfigError for a missing
/// record list, reference or channel, and what the run throws (an unstable loop).
[[nodiscard]] ValidationRun run_validation(const Config& config);

[[nodiscard]] nlohmann::json validation_json(const ValidationRun& run);
/// report.md, and with `plots` per record and channel an overlay of the measured and
/// predicted signals with their error, and the error's spectrum beside the measured one's.
void write_validation(const ValidationRun& run, const std::filesystem::path& dir, bool plots);

}  // namespace shakearray
