#include "shakearray/experiments/runs/plant_change_runs.hpp"

#include <cmath>
#include <stdexcept>

#include "shakearray/core/metrics.hpp"
#include "shakearray/core/record.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/validate.hpp"
#include "shakearray/experiments/output/output.hpp"

namespace shakearray {

const OnlineCase& OnlineDemo::at(const std::string& label) const {
  for (const OnlineCase& c : cases)
    if (c.label == label) return c;
  throw std::out_of_range("online demo has no case '" + label + "'");
}

double OnlineDemo::mean_db(const OnlineCase& c, double t0, double t1, double window_s) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t w = 0; w < c.window_mid_s.size(); ++w) {
    const double start = c.window_mid_s[w] - 0.5 * window_s, end = c.window_mid_s[w] + 0.5 * window_s;
    if (start >= t0 && end <= t1) {
      sum += c.h12_peak_db[w];
      ++n;
    }
  }
  return n > 0 ? sum / n : std::nan("");
}

OnlineDemo run_online_demo(const Config& base, const OnlineDemoOptions& how, std::vector<OnlineCompensator> cases) {
  const ModelParams model = base.model();
  if (model.n_tables() < 2) throw std::invalid_argument("online demo: H12 needs two tables or more");
  if (!model.lumped) throw std::invalid_argument("online demo: the specimen must be the lumped one (its f_p)");
  const SimulationOptions options = base.simulation_options();
  const double fs = options.sample_rate_hz;
  if (how.change.empty()) throw std::invalid_argument("online demo: no plant change given");
  const Config::PlantChange change = base.plant_change(how.change_at_s, how.change);
  const Reference quake = prepare_reference(load_record(base.record_spec()), base.motion_processing(), fs);
  const std::size_t n = quake.size();
  const auto segment = static_cast<std::size_t>(std::llround(how.segment_s * fs));
  const auto window = static_cast<std::size_t>(std::llround(how.window_s * fs));
  if (segment < 64 || window < segment || window > n)
    throw std::invalid_argument("online demo: windows of " + check::format_value(how.window_s) + " s and segments of " +
                                check::format_value(how.segment_s) + " s do not fit a run of " +
                                check::format_value(static_cast<double>(n) / fs) + " s");
  check_run_budget(n, model.n_tables(), fs, true);

  // Table 1: El Centro plus the identification noise; the others: El Centro.
  std::vector<double> noise = band_limited_noise(n, fs, how.noise_lo_hz, how.noise_hi_hz, how.seed);
  for (double& a : noise) a *= how.noise_rms_m_s2;
  std::vector<double> nv, nd;
  integrate_periodic(noise, fs, &nv, &nd);
  std::vector<Reference> refs(static_cast<std::size_t>(model.n_tables()), quake);
  for (std::size_t k = 0; k < n; ++k) {
    refs[0].acceleration_m_s2[k] += noise[k];
    refs[0].velocity_m_s[k] += nv[k];
    refs[0].displacement_m[k] += nd[k];
  }

  OnlineDemo demo;
  demo.change_at_s = change.at_s;
  demo.change = change.assignments;
  demo.fp_hz = model.lumped->natural_frequency_hz;
  const Config::OutputOptions output = base.simulation_output();
  for (OnlineCompensator& oc : cases) {
    OnlineCase c;
    c.label = oc.label;
    Simulator sim(model, options, std::move(oc.compensator));
    sim.require_digital_stable();
    sim.change_plant_at(change.at_s, change.after);
    TimeHistory log;
    TimeHistorySink keep(&log);
    MetricsAccumulator metrics(output.band_lo_hz, output.band_hi_hz);
    TeeSink all({&metrics, &keep});
    c.report = sim.run(std::span<const Reference>(refs), all);
    c.metrics = metrics.metrics();
    const std::vector<double> acc2 = log.channel("table2.acceleration_m_s2");
    // Windows from 2 s on (the start-up), as far as the run went.
    for (std::size_t start = static_cast<std::size_t>(2.0 * fs); start + window <= acc2.size(); start += window) {
      // Two inputs, the noise and El Centro: El Centro's share of table 2's motion removed.
      const std::span<const double> in[2] = {std::span<const double>(noise).subspan(start, window),
                                             std::span<const double>(quake.acceleration_m_s2).subspan(start, window)};
      const FrfEstimate e =
          h1_estimate(std::span<const std::span<const double>>(in), std::span<const double>(acc2).subspan(start, window),
                      fs, segment)[0];
      double peak = -400.0;
      for (std::size_t b = 0; b < e.f_hz.size(); ++b)
        if (e.f_hz[b] >= 0.5 * demo.fp_hz && e.f_hz[b] <= 2.0 * demo.fp_hz) peak = std::max(peak, db(e.h[b]));
      c.window_mid_s.push_back((static_cast<double>(start) + 0.5 * static_cast<double>(window)) / fs);
      c.h12_peak_db.push_back(peak);
    }
    if (const Compensator* comp = sim.compensator()) c.estimates = comp->estimates();
    demo.cases.push_back(std::move(c));
  }
  return demo;
}

}  // namespace shakearray
