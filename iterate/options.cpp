#include "shakearray/iterate/options.hpp"

#include "shakearray/core/validate.hpp"

namespace shakearray::iterate {

const ParamTable<IterateOptions>& IterateOptions::table() {
  using O = IterateOptions;
  static const ParamTable<O> t{
      number("identification_level", &O::identification_level, "1", Range::above(0.0),
             "noise RMS / the target acceleration's RMS"),
      number("identification_s", &O::identification_s, "s", Range::above(0.0), "length of the noise run"),
      band("identification_band_hz", &O::identification_lo_hz, &O::identification_hi_hz, "the noise's band"),
      number("segment_s", &O::segment_s, "s", Range::above(0.0), "Welch segments"),
      number("discard_s", &O::discard_s, "s", Range::at_least(0.0), "start of the noise run left out"),
      rng_seed("seed", &O::seed, "the noise's generator"),
      flag("sensor_noise", &O::sensor_noise, "sensor noise in the noise run"),
      flag("sensor_correction", &O::sensor_correction, "the model's sensor dynamics divided out, offline"),
      choice("mode", &O::mode, {"full", "diagonal"}, "full: the N x N matrix; diagonal: each table on its own"),
      number("beta", &O::beta, "1", Range::any(), "d(k+1) = d(k) + beta H+ (r - y(k))"),
      integer("max_iterations", &O::max_iterations, 1, 100, "corrected runs after run 0"),
      number("target_nrms_pct", &O::target_nrms_pct, "%", Range::any(),
             "stop when every table's in-band error is at or below"),
      number("divergence_growth", &O::divergence_growth, "1", Range::any(),
             "diverged when the error rises this fraction above the best run's"),
      band("band_hz", &O::band_lo_hz, &O::band_hi_hz, "corrected band"),
      number("regularization", &O::regularization, "1", Range::any(),
             "Tikhonov, relative to the largest singular value squared"),
      number("coherence_min", &O::coherence_min, "1", Range::any(), "bins below it are not corrected"),
      number("max_condition", &O::max_condition, "1", Range::any(), "a band bin above it is refused"),
      text("online", &O::online, "the online inverse reported beside it (\"\" for none)"),
      integer("online_passes", &O::online_passes, 1, 20, "runs of the record for the online inverse"),
  };
  return t;
}

void IterateOptions::validate() const {
  if (!(discard_s + segment_s <= identification_s))
    throw std::invalid_argument("iterate.discard_s = " + check::format_value(discard_s) +
                                " must leave a segment of the noise run (iterate.identification_s = " +
                                check::format_value(identification_s) + ")");
}

IterateOptions read_iterate_options(const Config& config) { return read_section<IterateOptions>(config, "iterate"); }

}  // namespace shakearray::iterate
