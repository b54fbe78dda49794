#pragma once
// The [identify] section of a configuration, owned by this layer and described once, by
// IdentifyOptions::table(): each key's name, unit, limits and help. The section's keys and
// their defaults are also in configs/default.toml (the commented file users copy from); a
// test holds the two equal.
//
// The record's channels are the sub-tables [identify.channels.NAME] (ChannelOptions); a
// registered kind's own options are the sub-table [identify.KIND] (kinds.hpp). The
// built-in kinds' options are flat keys of [identify] (fit, delay_s, modes, poles,
// max_delay_s), as configurations have always written them.

#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/core/param_table.hpp"
#include "shakearray/identify/lab_data.hpp"

namespace shakearray::identify {

/// One [identify.channels.NAME] table: where a channel is in the file and what it is.
struct ChannelOptions {
  std::string name;    // NAME
  std::string column;  // csv/text column name or 1-based index, .mat variable or dSPACE Name/Path ("" = NAME)
  std::string role;    // drive, displacement, acceleration, delta_p, force, reference
  std::string unit;    // lab_data.hpp's units ("" = the file's units line)
  double scale = 1.0;  // value in SI = raw * scale * unit
  std::string detrend = "auto";  // auto (by role: lab_data.hpp), mean, linear, none
  double range = 0.0;            // the recorder's full scale in the raw unit; 0: not stated
  [[nodiscard]] static const ParamTable<ChannelOptions>& table();
};

/// The reader's description of a configured channel.
[[nodiscard]] ChannelSpec channel_spec(const ChannelOptions& c);

struct IdentifyOptions {
  std::string data;  // the record (resolved: as given, else in datasets/)
  std::string format = "auto";
  std::string time = "time";
  double sample_rate_hz = 0.0;
  std::string kind = "hydraulic";
  std::string domain = "time";
  std::string hold = "zoh";
  std::string input = "drive";
  std::vector<std::string> outputs{"acceleration", "delta_p"};
  double band_lo_hz = 0.5, band_hi_hz = 300.0;
  double segment_s = 2.0;
  int max_iterations = 100;
  // The built-in kinds' options.
  std::vector<std::string> fit{"mass_kg",  "oil_stiffness_pa_per_m3", "kce_m5_per_n_s", "flow_gain_m3_per_s",
                               "valve_hz", "valve_zeta"};
  double delay_s = 0.0;
  int modes = 1;
  int poles = 2;
  double max_delay_s = 0.05;
  std::string reference;         // closed loop: the loop's reference channel (the input projected onto it)
  double projection_s = 0.2;       // the projection's FIR length each side [s]
  std::string order = "given";  // given: modes/poles as set; auto: the order the data support
  int max_order = 4;            // auto: orders 1..max_order tried
  std::string order_criterion = "bic";  // auto: bic or aic

  std::vector<ChannelOptions> channels;  // by name; not in table(): read from the sub-tables

  [[nodiscard]] static const ParamTable<IdentifyOptions>& table();
  /// What the table cannot say alone; throws std::invalid_argument naming the key.
  void validate() const;
};

/// [identify] and its channels, read and checked; the record's path resolved (core's
/// data_path). Throws ConfigError naming the key.
[[nodiscard]] IdentifyOptions read_identify_options(const Config& config);

}  // namespace shakearray::identify
