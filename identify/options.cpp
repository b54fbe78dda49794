#include "shakearray/identify/options.hpp"

#include "shakearray/core/resources.hpp"

namespace shakearray::identify {

const ParamTable<ChannelOptions>& ChannelOptions::table() {
  using C = ChannelOptions;
  static const ParamTable<C> t{
      text("column", &C::column, "column name or 1-based index; .mat variable, or dSPACE Name/Path"),
      choice("role", &C::role, {"drive", "displacement", "acceleration", "delta_p", "force", "reference"},
             "what the channel measures"),
      text("unit", &C::unit, "the raw value's unit (\"\": the file's units line)"),
      number("scale", &C::scale, "1", Range::any(), "value in SI = raw * scale * unit"),
      choice("detrend", &C::detrend, {"auto", "mean", "linear", "none"},
             "removed before every fit and fit percent (auto: mean of a sensor, none of a drive or reference)"),
      number("range", &C::range, "raw unit", Range::at_least(0.0),
             "the recorder's full scale: a value at or beyond it is clipped (0: not stated)"),
  };
  return t;
}

ChannelSpec channel_spec(const ChannelOptions& c) {
  ChannelSpec ch;
  ch.name = c.name;
  ch.column = c.column;
  ch.role = parse_role(c.role);
  ch.unit = c.unit;
  ch.scale = c.scale;
  if (c.detrend != "auto") ch.detrend = parse_detrend(c.detrend);
  ch.range = c.range;
  return ch;
}

const ParamTable<IdentifyOptions>& IdentifyOptions::table() {
  using O = IdentifyOptions;
  static const ParamTable<O> t{
      text("data", &O::data, "the record: .csv, a text export (MTS DAQ, 793, TestSuite...), .lvm, .mat (v5, v7.3) or .h5"),
      choice("format", &O::format, {"auto", "csv", "mts", "lvm", "mat", "h5"}, "auto: by extension"),
      text("time", &O::time, "time column or .mat variable (\"\": none, sample_rate_hz gives the rate)"),
      number("sample_rate_hz", &O::sample_rate_hz, "Hz", Range::at_least(0.0), "used only when time = \"\""),
      text("kind", &O::kind, "the model fitted (the registry of kinds.hpp)"),
      text("domain", &O::domain, "time (output error) or frequency (H1, coherence-weighted)"),
      text("hold", &O::hold, "zoh: the record is on the controller's clock; foh: it is not"),
      text("input", &O::input, "a channel name"),
      words("outputs", &O::outputs, "channel names"),
      band("band_hz", &O::band_lo_hz, &O::band_hi_hz, "the band the fit needs excited"),
      number("segment_s", &O::segment_s, "s", Range::above(0.0), "H1 segment length"),
      integer("max_iterations", &O::max_iterations, 1, 10000, "Ceres iterations per start"),
      words("fit", &O::fit, "hydraulic: the parameters fitted (identify.hpp)"),
      number("delay_s", &O::delay_s, "s", Range::half_open(0.0, 1.0), "hydraulic: the drive-to-valve delay's start"),
      integer("modes", &O::modes, 1, 1000, "specimen_modal: modes in the band"),
      integer("poles", &O::poles, 1, 1000, "transfer: poles (pairs, and one real if odd)"),
      number("max_delay_s", &O::max_delay_s, "s", Range::above(0.0), "transfer: the delay's upper bound"),
      text("reference", &O::reference,
           "closed loop: the loop's reference channel; the input is projected onto it before the fit (\"\": open loop)"),
      number("projection_s", &O::projection_s, "s", Range::above(0.0), "closed loop: the projection's FIR length each side"),
      choice("order", &O::order, {"given", "auto"},
             "specimen_modal, transfer: given (modes, poles as set) or auto (the order the data support)"),
      integer("max_order", &O::max_order, 1, 8, "order = auto: the orders tried, 1 to this"),
      choice("order_criterion", &O::order_criterion, {"bic", "aic"},
             "order = auto: the information criterion minimized (BIC or AIC)"),
  };
  return t;
}

void IdentifyOptions::validate() const {}

IdentifyOptions read_identify_options(const Config& config) {
  IdentifyOptions o = read_section<IdentifyOptions>(config, "identify");
  if (!o.data.empty()) o.data = data_path(o.data).string();
  const auto tables =
      config.subsections("identify.channels", "a channel is [identify.channels.NAME] with column, role, unit, scale");
  for (const auto& [name, fields] : tables) {
    ChannelOptions c;
    c.name = name;
    const std::string where = "identify.channels." + name;
    ParamMap given = fields;
    // A column given as a whole number is its 1-based index.
    if (auto it = given.find("column"); it != given.end())
      if (const auto* d = std::get_if<double>(&it->second)) it->second = check::format_value(*d);
    try {
      overlay_params(ChannelOptions::table(), given, c, where, where);
      if (!fields.contains("role"))
        throw ConfigError(where + ".role is required (drive, displacement, acceleration, delta_p, force, reference)");
      check_params(ChannelOptions::table(), c, where);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
    if (c.column.empty()) c.column = name;
    o.channels.push_back(c);
  }
  return o;
}

}  // namespace shakearray::identify
