// Speed of the time view: the dual-table loop under TVC on the 53.7 s El Centro record
// at 4096 Hz (target: at least 1000 times faster than real time, i.e. at most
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
#include <memory>
#include <numeric>

#include "shakearray/core/config.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/core/plant.hpp"
#include "shakearray/core/zoh_step.hpp"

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

// A black-box table model (core/lti_table.hpp) against the hydraulic one (target: a run on
// a transfer table costs no more than one on the hydraulic table): the same two tables,
// specimen and record, each table a 14 Hz pair and a 45 Hz real pole with a compliance
// (two states) and a 4.3 ms delay (17.6 ticks: the fractional step every tick), and the
// vRTHS transfer system (one table, seven states, no specimen).
TEST_CASE("dual transfer tables, El Centro 53.7 s at 4096 Hz", "[speed]") {
  const Setup& s = setup();
  Config c;
  for (const char* a : {"table.model=transfer", "table.transfer.pole_pairs=[[14.0, 0.6]]", "table.transfer.real_poles_hz=[45.0]",
                        "table.delay_s=0.0043", "table.compliance.num=[1.0]", "table.compliance.den=[6000.0, 2.0e5, 4.0e7]"})
    c.set(a);
  Simulator hydraulic(s.params, SimulationOptions{});
  Simulator transfer(c.model(), SimulationOptions{});
  report("hydraulic tables under TVC", hydraulic);
  report("transfer tables, compliance, 4.3 ms delay", transfer);
  Config v;
  v.merge_file(std::string(SHAKEARRAY_SOURCE_DIR) + "/configs/vrths_transfer_system.toml");
  Simulator vrths(v.model(), SimulationOptions{});
  report("vRTHS transfer system (1 table)", vrths);
  TimeHistory log;
  BENCHMARK("hydraulic tables, one run") { return sim_run_samples(hydraulic, s, log); };
  BENCHMARK("transfer tables, one run") { return sim_run_samples(transfer, s, log); };
}

// Scale (target: N = 64 tables in seconds). The 64-table loop on the same record,
// the rows into the metrics as they come (no log held), and the frequency view over the
// default 1001 frequencies; one timing each (the set-up, discretization included, timed
// apart).
TEST_CASE("64 tables on one specimen", "[speed][scale]") {
  const Setup& s = setup();
  Config c;
  c.set("array.tables=64");
  const ModelParams p = c.model();
  auto seconds = [](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::unique_ptr<Simulator> sim;
  const double t_setup = seconds([&] { sim = std::make_unique<Simulator>(p, SimulationOptions{}); });
  MetricsAccumulator metrics;
  RunReport r;
  const double t_run = seconds([&] { r = sim->run(std::span<const Reference>(&s.reference, 1), metrics); });
  REQUIRE(r.status == RunStatus::kOk);
  ClosedLoop loop;
  const double t_loop = seconds([&] { loop = build_closed_loop(p); });
  const std::vector<double> f = log_frequencies(0.1, 200.0, 1001);
  double sink = 0.0;
  const double t_freq = seconds([&] {
    for (double fk : f) sink += std::abs(loop.acceleration_frf(fk)(0, 0));
  });
  REQUIRE(std::isfinite(sink));
  std::printf(
      "64 tables, %zu ticks: simulator set-up %.2f s, run with streamed metrics %.2f s (real-time factor %.1f); "
      "loop build and poles %.2f s, 1001 frequencies %.2f s\n",
      s.reference.size(), t_setup, t_run, s.reference.duration_s() / t_run, t_loop, t_freq);
}

// The zero-order-hold step of the paper's plant alone (20 states, 2 inputs), chained as in
// the simulator (each step's state is the next one's input): the SIMD kernel the simulator
// uses (dense_kernel.hpp) against Eigen's product; the mean of 10^6 steps.
TEST_CASE("the plant's step alone: SIMD kernel against Eigen", "[speed][kernel]") {
  const ModelParams p = Config().model();
  const StateSpace plant = plant_state_space(p, PlantDelay::kNone);
  std::vector<int> input_block{0, 1};
  const ZohStep step(plant, 1.0 / 4096.0, plant_state_blocks(p), input_block, ZohStep::Form::kDense);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(plant.nx()), y(plant.nx()), u = Eigen::VectorXd::Ones(plant.nu());
  const int steps = 1000000;
  auto ns = [&](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) f();
    return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / steps;
  };
  const double t_kernel = ns([&] {
    step.apply(x, u, &y);
    x.swap(y);
  });
  const double t_unchained = ns([&] { step.apply(x, u, &y); });
  const Eigen::MatrixXd& Phi = step.phi();
  const Eigen::MatrixXd& Gamma = step.gamma();
  const double t_eigen = ns([&] {
    y.noalias() = Phi * x;
    y.noalias() += Gamma * u;
    x.swap(y);
  });
  std::printf(
      "the plant's step (%ld states): SIMD kernel (%s) %.1f ns (%.1f ns a step when the steps do not wait on each "
      "other), Eigen %.1f ns\n",
      static_cast<long>(plant.nx()), DenseKernel::target(), t_kernel, t_unchained, t_eigen);
  CHECK(x.allFinite());
}
