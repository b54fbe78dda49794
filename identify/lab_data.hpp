#pragma once
// Lab records in, as channels in SI units on one uniform time base, checked.
//
// Formats:
//   csv  a header row of column names, an optional row of units (at least half of them
//        units), then rows of numbers, separated by commas, semicolons or tabs; a field in
//        double quotes may hold the separator ("" is a quote). Lines starting with #, % or !
//        before the header are comments.
//   Every text format: a UTF-8 byte-order mark is dropped, and lines end at CRLF, LF or a
//   lone CR.
//   mts  an MTS-style text export: a few free header lines, a line of column names, an
//        optional line of units, then whitespace- or tab-separated numbers. The data start
//        at the first line whose every field is a number.
//   mat  MATLAB v5 or v7.3 through libmatio. A channel's `column` is either a plain numeric
//        variable (a vector) or, in the dSPACE ControlDesk recorder layout (a struct
//        holding X.Data, the time, and an array Y whose elements carry Name, Path and
//        Data), the Name or the Path of an element of Y.
//   auto by extension: .mat is mat, .csv is csv, anything else mts.
//
// A channel's value in SI = raw value * scale * unit factor. Units: m, mm, cm, um (length);
// m/s2 (m/s^2), cm/s2, mm/s2, g (acceleration); N, kN, MN (force); Pa, kPa, MPa, bar, psi
// (pressure); V, mV, 1 (drive, normalized: the scale turns volts into a valve opening).
// A sensor's channel in volts (V, mV) is in its role's quantity, with its calibration as
// the scale (SI units per volt: m/V, m/s^2/V, N/V), as DAQs record every channel in volts.
// An empty unit takes the unit the file states (a units line, a unit in brackets after a
// column's name, an LVM Y_Unit_Label, an HDF5 "units" attribute), else it is an error.
//
// Checks, each an error (LabDataError) naming the channel and the sample:
//   - the time strictly increasing; a gap (a step above 1.5 times the median step);
//   - a value that is NaN or infinite, or beyond kMaxSiMagnitude (1e100 in SI: squared
//     and summed over a record, a fit's numbers must stay finite);
//   - a channel whose largest magnitude is below kMinSiMagnitude (1e-100: its squares
//     would vanish), and a channel scale outside [1e-15, 1e15];
//   - clipping (a clipped ADC or a saturated amplifier): a run of at least 2 samples held
//     exactly at the channel's maximum or minimum where the signal was heading past it. A
//     parabola fitted to the 6 samples on each side of the run (least squares) must not
//     pass the level inside the run by more than 3 quanta of the channel (its smallest
//     step between distinct values) plus 0.1 % of its range. A noise-free digital
//     command that sits at its amplitude for a few samples of every peak, as it is
//     quantized, so passes; a signal cut flat does not. A value at or beyond the recorder's
//     stated full scale (ChannelSpec::range, in the raw unit) is clipping too;
//   - a constant channel.
// Offsets and trends: each channel is detrended as it is read (ChannelSpec::detrend: the
// mean by default, a least-squares line, or nothing), as a lab removes a sensor's offset
// before it fits; what was removed is kept (LabChannel::offset, slope_per_s). The fits then
// remove the same from their time-domain residuals and from the model's output before a
// fit percent (remove_trend), so an offset sits neither in a fit nor in its comparison.
// The time step's jitter (RMS and worst deviation from the median step) is reported, not
// refused: the record is treated as uniform at 1 / median step.
// The band check is separate (check_excitation): the input's spectrum must reach, in every
// third-octave of the band a fit needs, within 40 dB of its strongest third-octave.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace shakearray::identify {

class LabDataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The range of a record's values in SI units that a fit takes (see the checks above).
inline constexpr double kMaxSiMagnitude = 1e100, kMinSiMagnitude = 1e-100;
/// The most values a .mat variable may claim (a channel of 10^8 samples: 2.8 hours at
/// 10 kHz), refused before it is read.
inline constexpr std::uint64_t kMaxMatValues = 100'000'000;
/// The sample rates a lab record may have [Hz].
inline constexpr double kMinLabRateHz = 1.0, kMaxLabRateHz = 1.0e4;
/// The range of a channel's `scale` magnitude.
inline constexpr double kMinScale = 1e-15, kMaxScale = 1e15;

enum class Quantity { kLength, kAcceleration, kForce, kPressure, kDrive };
/// Turns off HDF5's printing of its error stack for the calling thread (libmatio's v7.3
/// backend prints it on every failure, before our one-line error); nothing where HDF5 is
/// not loaded.
void quiet_hdf5() noexcept;

[[nodiscard]] const char* to_string(Quantity q) noexcept;
[[nodiscard]] const char* si_unit(Quantity q) noexcept;  // "m", "m/s^2", "N", "Pa", "1"

struct Unit {
  Quantity quantity = Quantity::kDrive;
  double to_si = 1.0;
};
/// Throws LabDataError naming the text and the units known.
[[nodiscard]] Unit parse_unit(std::string_view text);

/// What a channel measures. The role fixes the quantity its unit must have, but for
/// `reference` (a command or reference signal), which takes a unit of any quantity.
enum class Role { kDrive, kDisplacement, kAcceleration, kDeltaP, kForce, kReference };
[[nodiscard]] Role parse_role(std::string_view text);  // throws LabDataError
[[nodiscard]] const char* to_string(Role r) noexcept;
/// The quantity a role's unit must measure (reference: acceleration, its usual quantity, but
/// any is taken).
[[nodiscard]] Quantity quantity_of(Role r) noexcept;

/// What is removed from a channel before it is fitted: nothing, its mean, or its
/// least-squares line.
enum class Detrend { kNone, kMean, kLinear };
[[nodiscard]] Detrend parse_detrend(std::string_view text);  // throws LabDataError
/// The detrending a channel of role r gets when none is given (ChannelSpec::detrend).
[[nodiscard]] Detrend default_detrend(Role r) noexcept;
[[nodiscard]] const char* to_string(Detrend d) noexcept;

/// Removes from x[0..n) its mean (kMean) or its least-squares line over the sample index
/// (kLinear), in place; T is double or a ceres::Jet (the projection is linear).
template <class T>
void remove_trend(T* x, std::size_t n, Detrend d) {
  if (d == Detrend::kNone || n == 0) return;
  T mean = T(0.0);
  for (std::size_t i = 0; i < n; ++i) mean += x[i];
  mean /= T(static_cast<double>(n));
  if (d == Detrend::kMean) {
    for (std::size_t i = 0; i < n; ++i) x[i] -= mean;
    return;
  }
  const double mid = 0.5 * static_cast<double>(n - 1);
  double tt = 0.0;
  T tx = T(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) - mid;
    tt += t * t;
    tx += T(t) * x[i];
  }
  const T slope = tt > 0.0 ? T(tx / tt) : T(0.0);
  for (std::size_t i = 0; i < n; ++i) x[i] -= mean + slope * T(static_cast<double>(i) - mid);
}

struct ChannelSpec {
  ChannelSpec() = default;
  ChannelSpec(std::string name_, std::string column_, Role role_, std::string unit_ = "", double scale_ = 1.0,
              std::optional<Detrend> detrend_ = std::nullopt, double range_ = 0.0)
      : name(std::move(name_)), column(std::move(column_)), role(role_), unit(std::move(unit_)), scale(scale_),
        detrend(detrend_), range(range_) {}
  std::string name;    // the name fits and reports use
  std::string column;  // csv/mts: column name or 1-based index; mat: variable, or dSPACE Name or Path
  Role role = Role::kAcceleration;
  std::string unit;  // "" = from the file
  double scale = 1.0;
  /// Unset: by role, the mean of a sensor, nothing from a drive or a reference (a digital
  /// command has no offset to remove, and starts at rest: taking its mean away would put a
  /// step at its start).
  std::optional<Detrend> detrend;
  double range = 0.0;  // the recorder's full scale in the raw unit (|raw| >= range is clipped); 0: not stated
};

struct LabDataSpec {
  std::filesystem::path file;
  std::string format = "auto";  // auto | csv | mts | mat
  /// The time column (csv/mts name or index, mat variable); "" with mat = the dSPACE X.Data
  /// if the file has that layout. If there is no time channel, sample_rate_hz is required.
  std::string time_column = "time";
  double sample_rate_hz = 0.0;
  std::vector<ChannelSpec> channels;
};

struct LabChannel {
  std::string name, column;
  Role role = Role::kAcceleration;
  std::string unit;  // as given (the file's or the config's)
  std::vector<double> si;  // detrended
  Quantity quantity = Quantity::kAcceleration;  // what the unit measures; si is in its SI unit
  Detrend detrend = Detrend::kMean;
  double offset = 0.0;       // what was removed at the first sample [SI]: the mean, or the line's value there
  double slope_per_s = 0.0;  // and its slope [SI / s] (kLinear)
};

struct LabRecord {
  std::string file, format;
  double fs_hz = 0.0;
  std::size_t samples = 0;
  double jitter_rms = 0.0;    // RMS of (step - median) / median
  double jitter_worst = 0.0;  // worst |step - median| / median
  std::string time_source;     // what timed it: "column 'Time' [ms]", "the header's Sampling Interval (0.001 s)"...
  std::vector<std::string> notes;  // what the reader did that a user should know (a date-time read, LVM segments joined)
  std::vector<LabChannel> channels;
  /// The channel named `name`; throws LabDataError listing the names there are.
  [[nodiscard]] const LabChannel& channel(const std::string& name) const;
};

/// Reads and checks a record. Throws LabDataError (file, channel, sample) on any problem.
[[nodiscard]] LabRecord read_lab_data(const LabDataSpec& spec);

/// The same from text already read (csv or mts), for tests and the fuzzer.
[[nodiscard]] LabRecord parse_lab_text(const LabDataSpec& spec, std::string_view text, const std::string& format);

/// Throws LabDataError if `input` does not excite [f_lo, f_hi] (see the header); `why`
/// says what needs the band, for the message.
void check_excitation(const std::vector<double>& input, double fs_hz, double f_lo_hz, double f_hi_hz,
                      const std::string& input_name, const std::string& why);

}  // namespace shakearray::identify
