// Speed of the time view: the dual-table loop under TVC on the 53.7 s El Centro record
// at 4096 Hz (issue 3 target: at least 1000 times faster than real time, i.e. at most
// 54 ms a run, on one core, for the linear model; the nonlinear model reported beside it).
//
//   cmake -S . -B build -DSHAKEARRAY_BUILD_BENCH=ON && cmake --build build -j2 --target shakearray_bench
//   ./build/bench/shakearray_bench
//
// Setup (record, references, discretization) is outside the timed region. Besides
// Catch2's own statistics, each case prints the real-time factor for the mean and the
// worst of 20 runs.
#define CATCH_CONFIG_MAIN
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "shakearray/core/config.hpp"
#include "shakearray/core/simulator.hpp"

namespace {

using namespace shakearray;

struct Setup {
  ModelParams params;
  Reference reference;
  double record_s = 0.0;
};

const Setup& setup() {
  static const Setup s = [] {
    Setup out;
    const Config c;
    out.params = c.model();
    const GroundMotion g = load_record(c.record_spec());
    out.record_s = g.duration_s();
    out.reference = prepare_reference(g, c.motion_processing(), 4096.0);
    return out;
  }();
  return s;
}

std::size_t sim_run_samples(Simulator& sim, const Setup& s, TimeHistory& log) {
  return sim.run(std::span<const Reference>(&s.reference, 1), &log).samples;
}

void report(const char* name, Simulator& sim) {
  const Setup& s = setup();
  TimeHistory log;
  (void)sim.run(std::span<const Reference>(&s.reference, 1), &log);  // warm-up, sizes the log
  std::vector<double> ms;
  for (int i = 0; i < 20; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const RunReport r = sim.run(std::span<const Reference>(&s.reference, 1), &log);
    const auto t1 = std::chrono::steady_clock::now();
    REQUIRE(r.status == RunStatus::kOk);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  double var = 0.0;
  for (double v : ms) var += (v - mean) * (v - mean);
  const double sd = std::sqrt(var / static_cast<double>(ms.size() - 1));
  const double worst = *std::max_element(ms.begin(), ms.end());
  const double sim_s = s.reference.duration_s();
  std::printf(
      "%-44s %zu ticks (%.2f s simulated, record %.2f s): mean %.2f ms, sd %.2f ms, worst %.2f ms; "
      "real-time factor %.0f (mean), %.0f (worst)\n",
      name, s.reference.size(), sim_s, s.record_s, mean, sd, worst, 1e3 * sim_s / mean, 1e3 * sim_s / worst);
}

}  // namespace

TEST_CASE("dual tables under TVC, El Centro 53.7 s at 4096 Hz", "[speed]") {
  const Setup& s = setup();
  SimulationOptions linear;
  Simulator lin(s.params, linear);
  SimulationOptions nonlinear;
  nonlinear.valve_flow_nonlinearity = true;
  Simulator nl(s.params, nonlinear);
  report("linear model (exact ZOH step)", lin);
  report("nonlinear valve flow (RK4, 4 substeps)", nl);

  TimeHistory log;
  BENCHMARK("linear model, one run") { return sim_run_samples(lin, s, log); };
  BENCHMARK("nonlinear valve flow, one run") { return sim_run_samples(nl, s, log); };
}
