// Speed of the robustness suite (experiments/suite/suite.hpp): one run of a suite
// (the frequency view of the digital loop, the time-view run with its metrics), and its
// parts: the run to a sink that keeps nothing, and the same with the metrics computed
// as the rows come.
//
//   ./build/bench/shakearray_bench "[suite]"
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>

#include "shakearray/core/config.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/suite/suite.hpp"

namespace {

using namespace shakearray;

template <class F>
double mean_ms(int repeats, F&& f) {
  f();  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < repeats; ++i) f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / repeats;
}

// The default configuration, its El Centro references at 4096 Hz and a simulator of TVC alone.
struct ElCentro {
  Config config;
  ModelParams model = config.model();
  Reference reference = prepare_reference(load_record(config.record_spec()), config.motion_processing(), 4096.0);
  Simulator sim{model, config.simulation_options()};
  DiscardSink discard;
  // The mean time of a run to a sink that keeps nothing.
  double run_ms(int repeats) {
    return mean_ms(repeats, [&] { (void)sim.run(std::span<const Reference>(&reference, 1), discard); });
  }
};

}  // namespace

TEST_CASE("suite: one run and its parts, El Centro at 4096 Hz", "[suite]") {
  ElCentro e;
  const Config& c = e.config;
  const Reference& ref = e.reference;
  Simulator& sim = e.sim;
  const double t_run = e.run_ms(10);
  const double t_metrics = mean_ms(10, [&] {
    MetricsAccumulator m;
    (void)sim.run(std::span<const Reference>(&ref, 1), m);
    (void)m.metrics();
  });
  const double t_reference =
      mean_ms(3, [&] { (void)prepare_reference(load_record(c.record_spec()), c.motion_processing(), 4096.0); });
  const SuiteSpec spec =
      SuiteSpec::parse("[axes]\ncompensators = [{ name = \"none\" }, { name = \"ffc\" }]\n", "bench", ".");
  const std::vector<SuiteRun> runs = expand_suite(spec);
  ReferenceCache cache;
  const double t_row_tvc = mean_ms(5, [&] { (void)run_suite_row(spec, runs[0], &cache); });
  const double t_row_ffc = mean_ms(5, [&] { (void)run_suite_row(spec, runs[1], &cache); });
  std::printf(
      "suite parts, %zu ticks: the run to a sink that keeps nothing %.1f ms; with the metrics %.1f ms; the "
      "record's references prepared %.1f ms (once per record and process: ReferenceCache); one suite row, TVC "
      "%.1f ms, FFC %.1f ms\n",
      ref.size(), t_run, t_metrics, t_reference, t_row_tvc, t_row_ffc);
  CHECK(t_row_tvc > 0.0);
}

// One tick of the simulator (the mean over the El Centro run, TVC alone, linear) and a
// 2000-point frequency response of the dual-table loop (target: <= 2 ms), by the
// exact evaluator (Hessenberg form, frequency_response of state_space.hpp) and by the
// modal form (one eigendecomposition, then a few hundred operations a point).
TEST_CASE("simulator tick and a 2000-point frequency response", "[suite][frf]") {
  ElCentro e;
  const ModelParams& p = e.model;
  const Reference& ref = e.reference;
  const double t_run = e.run_ms(20);
  const std::vector<double> f = log_frequencies(0.1, 200.0, 2000);
  const ClosedLoop loop = build_closed_loop(p);
  double sink = 0.0;
  const double t_exact = mean_ms(10, [&] {
    for (double fk : f) sink += std::abs(loop.acceleration_response(fk)(0, 0));
  });
  // The table accelerations' response to the references (N x 3N), as the report's Bode
  // figures and the suite read it.
  std::vector<Eigen::Index> acc;
  for (int i = 0; i < p.n_tables(); ++i) acc.push_back(plant_output(i, PlantOutput::kAcceleration));
  const StateSpace accel = select_outputs(loop.feedback_loop, acc);
  const double t_modal_build = mean_ms(10, [&] { (void)ModalEvaluator(accel); });
  const ModalEvaluator modal(accel);
  Eigen::MatrixXcd H;
  const double t_modal = mean_ms(10, [&] {
    for (double fk : f) {
      modal.response(fk, H);
      sink += std::abs(H(0, 0));
    }
  });
  std::printf(
      "one simulator tick (TVC, linear, 2 tables): %.1f ns (a run of %zu ticks %.2f ms, real-time factor %.0f); "
      "2000 frequencies of the dual-table loop (%ld states, table accelerations from the %ld references): exact "
      "%.2f ms, modal %.2f ms (+ %.2f ms to build it)\n",
      1e6 * t_run / static_cast<double>(ref.size()), ref.size(), t_run, 1e3 * ref.duration_s() / t_run,
      static_cast<long>(loop.feedback_loop.nx()), static_cast<long>(accel.nu()), t_exact, t_modal, t_modal_build);
  CHECK(std::isfinite(sink));
}

// The metrics' parts on one El Centro run's rows (TVC): the four cross-correlation delays
// (acceleration and displacement of two tables), the four FAS decimators, and the
// amplitude spectra of the decimated records; the mean of 10 each.
TEST_CASE("suite: the metrics' parts", "[suite][metrics]") {
  ElCentro e;
  TimeHistory log;
  TimeHistorySink sink(&log);
  (void)e.sim.run(std::span<const Reference>(&e.reference, 1), sink);
  const std::size_t n = log.samples;
  std::vector<std::vector<double>> cols;
  for (const char* name : {"table1.acceleration_m_s2", "table1.reference_acceleration_m_s2", "table1.displacement_m",
                           "table1.reference_displacement_m"})
    cols.push_back(log.channel(name));
  const double t_lag = mean_ms(10, [&] {
    for (int t = 0; t < 2; ++t)
      for (int s = 0; s < 2; ++s) {
        LagCorrelator c(409);
        for (std::size_t k = 0; k < n; ++k) c.push(cols[2 * s][k], cols[2 * s + 1][k]);
        (void)c.delay_s(4096.0);
      }
  });
  std::vector<double> dec;
  const double t_fir = mean_ms(10, [&] {
    for (int t = 0; t < 4; ++t) {
      FasDecimator d(4096.0, 50.0);
      for (std::size_t k = 0; k < n; ++k) d.push(cols[t % 2][k]);
      dec = d.finish();
    }
  });
  const double t_fas = mean_ms(10, [&] {
    for (int t = 0; t < 4; ++t) (void)fourier_amplitude_spectrum(dec, 8.0 / 4096.0);
  });
  std::printf("metrics' parts, %zu rows: 4 delays %.1f ms, 4 FAS decimators %.1f ms (%zu outputs), 4 spectra %.1f ms\n",
              n, t_lag, t_fir, dec.size(), t_fas);
  CHECK(!dec.empty());
}
