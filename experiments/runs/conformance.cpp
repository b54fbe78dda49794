#include "shakearray/experiments/runs/conformance.hpp"

#include "shakearray/compensators/framework/chain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "shakearray/core/config.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/simulator.hpp"

namespace shakearray {

bool ConformanceReport::passed() const noexcept {
  for (const auto& c : checks)
    if (!c.passed && !c.skipped) return false;
  return true;
}

std::string ConformanceReport::text() const {
  std::string s;
  for (const auto& c : checks)
    s += "conformance " + compensator + ", N = " + std::to_string(c.n_tables) + ", " + c.name + ": " +
         (c.skipped  ? "skipped"
          : c.passed ? "ok"
                     : "FAILED") +
         (c.detail.empty() ? "" : " (" + c.detail + ")") + "\n";
  return s;
}

namespace {

// Plausible sizes of each loop signal, for seeded test inputs.
double scale_of(LoopSignal s) {
  switch (s) {
    case LoopSignal::kReferenceAcceleration:
    case LoopSignal::kMeasuredAcceleration:
      return 1.0;  // m/s^2
    case LoopSignal::kReferenceVelocity:
    case LoopSignal::kMeasuredVelocity:
      return 0.05;  // m/s
    case LoopSignal::kReferenceDisplacement:
    case LoopSignal::kMeasuredDisplacement:
      return 0.005;  // m
    case LoopSignal::kMeasuredDeltaP:
      return 1e6;  // Pa
    case LoopSignal::kMeasuredForce:
      return 1e4;  // N
    default:
      return 0.01;  // drive
  }
}

std::vector<double> seeded_signals(int N, std::size_t ticks, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> v(ticks * static_cast<std::size_t>(N * kLoopSignalsPerTable));
  for (std::size_t k = 0; k < v.size(); ++k)
    v[k] = scale_of(static_cast<LoopSignal>(static_cast<int>(k % kLoopSignalsPerTable))) * normal(rng);
  return v;
}

// Steps `c` over the given rows of signals as the loop does (step_with_command); returns
// every correction, per tick its 3N command values, then its N drive values.
std::vector<double> step_through(Compensator& c, int N, double fs, const std::vector<double>& values) {
  const std::size_t width = static_cast<std::size_t>(N * kLoopSignalsPerTable);
  std::vector<double> out, corr(static_cast<std::size_t>(N)), cmd(static_cast<std::size_t>(N * kCommandPerTable));
  for (std::size_t k = 0; k * width < values.size(); ++k) {
    const LoopSignals in{N, static_cast<double>(k) / fs, 1.0 / fs,
                         std::span<const double>(values.data() + k * width, width)};
    c.step_with_command(in, cmd, corr);
    out.insert(out.end(), cmd.begin(), cmd.end());
    out.insert(out.end(), corr.begin(), corr.end());
  }
  return out;
}

// Where output `name` of a realization lands among the 4N corrections (3N command, N drive).
std::size_t correction_slot(const std::string& name, int N) {
  const auto [t, sig] = split_table_signal(name);
  if (const int port = output_port(sig); port > 0) return static_cast<std::size_t>(kCommandPerTable * t + port - 1);
  return static_cast<std::size_t>(kCommandPerTable * N + t);
}

}  // namespace

ConformanceReport check_conformance(const CompensatorRegistry& registry, const std::string& name,
                                    const ConformanceOptions& opt) {
  return check_conformance(name, [&](const CompensatorContext& ctx) { return registry.create(name, opt.params, ctx); },
                           opt);
}

ConformanceReport check_chain_conformance(const CompensatorRegistry& registry, const std::vector<std::string>& names,
                                          const ConformanceOptions& opt) {
  std::string label;
  for (const std::string& n : names) label += (label.empty() ? "" : "+") + n;
  return check_conformance(
      label,
      [&](const CompensatorContext& ctx) -> std::unique_ptr<Compensator> {
        std::vector<std::unique_ptr<Compensator>> members;
        for (const std::string& n : names) members.push_back(registry.create(n, {}, ctx));
        return std::make_unique<CompensatorChain>(std::move(members), *ctx.model);
      },
      opt);
}

ConformanceReport check_conformance(const std::string& label, const ConformanceFactory& make,
                                    const ConformanceOptions& opt) {
  ConformanceReport rep;
  rep.compensator = label;
  const double fs = opt.sample_rate_hz;
  for (int N : opt.n_tables) {
    auto add = [&](std::string check, bool ok, std::string detail = "", bool skipped = false) {
      rep.checks.push_back({std::move(check), N, ok, skipped, std::move(detail)});
    };
    Config config;
    config.set("array.tables=" + std::to_string(N));
    const ModelParams model = config.model();
    CompensatorContext ctx;
    ctx.model = &model;
    ctx.sample_rate_hz = fs;
    ctx.measured = {"displacement", "velocity", "acceleration", "delta_p", "force"};
    std::unique_ptr<Compensator> c;
    try {
      c = make(ctx);
      add("builds", c != nullptr, c ? "" : "the factory returned nullptr");
    } catch (const std::exception& e) {
      add("builds", false, e.what());
    }
    if (!c) continue;

    const std::vector<double> values = seeded_signals(N, 1000, 20261213);
    const std::vector<double> first = step_through(*c, N, fs, values);
    bool finite = true;
    for (double v : first) finite = finite && std::isfinite(v);
    add("finite", finite, finite ? "" : "a correction is not finite");
    // ports: a compensator without the command port writes no command correction.
    if ((c->ports() & kCommandPort) == 0) {
      const std::size_t per = static_cast<std::size_t>(N * (kCommandPerTable + 1));
      bool none = true;
      for (std::size_t k = 0; k < first.size(); ++k)
        none = none && (k % per >= static_cast<std::size_t>(N * kCommandPerTable) || first[k] == 0.0);
      add("ports", none, none ? "" : "it writes a command correction but ports() has no kCommandPort");
    } else {
      add("ports", true);
    }

    if (opt.count_allocations) {
      const std::size_t width = static_cast<std::size_t>(N * kLoopSignalsPerTable);
      std::vector<double> corr(static_cast<std::size_t>(N)), cmd(static_cast<std::size_t>(N * kCommandPerTable));
      const LoopSignals in{N, 0.0, 1.0 / fs, std::span<const double>(values.data(), width)};
      const long n = opt.count_allocations([&] {
        for (int k = 0; k < 1000; ++k) c->step_with_command(in, cmd, corr);
      });
      add("no allocation", n == 0, n == 0 ? "" : std::to_string(n) + " allocations in 1000 steps");
    } else {
      add("no allocation", false, "no allocation counter given", true);
    }

    // reset(): the same step sequence again, and the same time-view run again.
    c->reset();
    const std::vector<double> again = step_through(*c, N, fs, values);
    bool same = again == first;
    std::string detail = same ? "" : "a step sequence after reset() differs from the first";
    try {
      SimulationOptions so;
      so.sample_rate_hz = fs;
      Simulator sim(model, so, make(ctx));
      Reference r;
      r.fs_hz = fs;
      r.acceleration_m_s2 = band_limited_noise(static_cast<std::size_t>(fs), fs, 0.5, 30.0, 7);
      integrate_periodic(r.acceleration_m_s2, fs, &r.velocity_m_s, &r.displacement_m);
      TimeHistory a, b;
      const RunReport ra = sim.run(std::span<const Reference>(&r, 1), &a);
      const RunReport rb = sim.run(std::span<const Reference>(&r, 1), &b);
      const bool runs_same =
          ra.samples == rb.samples && ra.status == rb.status &&
          a.data.topRows(static_cast<Eigen::Index>(a.samples)) == b.data.topRows(static_cast<Eigen::Index>(b.samples));
      if (!runs_same) detail += std::string(detail.empty() ? "" : "; ") + "two time-view runs differ";
      same = same && runs_same;
    } catch (const std::exception& e) {
      same = false;
      detail += std::string(detail.empty() ? "" : "; ") + e.what();
    }
    add("reset", same, detail);

    // declared signals: the same corrections, bit for bit, from a fresh instance whose
    // undeclared signals carry other values (a suite computes once the runs that differ
    // only in a signal no compensator of theirs reads: suite.hpp).
    try {
      const std::vector<std::string> req = c->required_signals();
      std::vector<double> other = values;
      const std::vector<double> noise = seeded_signals(N, 1000, 20261222);
      std::string undeclared;
      for (int s = 0; s < kLoopSignalsPerTable; ++s) {
        const std::string_view sname = kLoopSignalNames[s];
        if (std::find(req.begin(), req.end(), sname) != req.end()) continue;
        undeclared += (undeclared.empty() ? "" : ", ") + std::string(sname);
        for (std::size_t k = static_cast<std::size_t>(s); k < other.size(); k += kLoopSignalsPerTable)
          other[k] = noise[k];
      }
      const std::unique_ptr<Compensator> fresh = make(ctx);
      const bool declared = step_through(*fresh, N, fs, other) == first;
      add("declared signals", declared,
          declared ? "" : "its corrections change with a signal it does not declare in required_signals() (one of: " +
                              undeclared + ")");
    } catch (const std::exception& e) {
      add("declared signals", false, e.what());
    }

    // Time view against frequency view, for LTI compensators.
    const StateSpace* real = c->realization();
    if (!real) {
      add("views agree", false, "no realization() given: adaptive, or not declared LTI", true);
      continue;
    }
    double worst = 0.0;
    std::string where;
    const std::size_t width = static_cast<std::size_t>(N * kLoopSignalsPerTable);
    const auto settle = static_cast<std::size_t>(7.0 * fs), fit = static_cast<std::size_t>(fs);
    for (Eigen::Index k = 0; k < real->nu(); ++k) {
      const std::size_t idx = loop_signal_index(real->inputs[static_cast<std::size_t>(k)].name);
      for (double f : {1.0, 5.0, 20.0}) {
        const Eigen::MatrixXcd H = frequency_response(*real, f);
        // Per correction (3N command values, N drives): the sum of the outputs that land there.
        const int nw = N * (kCommandPerTable + 1);
        Eigen::VectorXcd expect = Eigen::VectorXcd::Zero(nw);
        for (Eigen::Index j = 0; j < real->ny(); ++j)
          expect(static_cast<Eigen::Index>(correction_slot(real->outputs[static_cast<std::size_t>(j)].name, N))) +=
              H(j, k);
        c->reset();
        std::vector<double> v(width, 0.0), corr(static_cast<std::size_t>(N)),
            cmd(static_cast<std::size_t>(N * kCommandPerTable));
        Eigen::MatrixXd X(static_cast<Eigen::Index>(fit), 3);
        Eigen::MatrixXd Y(static_cast<Eigen::Index>(fit), nw);
        const double w = 2.0 * std::numbers::pi * f;
        for (std::size_t t = 0; t < settle + fit; ++t) {
          const double tt = static_cast<double>(t) / fs;
          v[idx] = std::sin(w * tt);
          c->step_with_command(LoopSignals{N, tt, 1.0 / fs, v}, cmd, corr);
          if (t >= settle) {
            const auto r = static_cast<Eigen::Index>(t - settle);
            X(r, 0) = std::sin(w * tt);
            X(r, 1) = std::cos(w * tt);
            X(r, 2) = 1.0;
            for (int i = 0; i < N * kCommandPerTable; ++i) Y(r, i) = cmd[static_cast<std::size_t>(i)];
            for (int i = 0; i < N; ++i) Y(r, N * kCommandPerTable + i) = corr[static_cast<std::size_t>(i)];
          }
        }
        const Eigen::MatrixXd coef = X.colPivHouseholderQr().solve(Y);
        const double scale = std::max(expect.cwiseAbs().maxCoeff(), 1e-300);
        for (int i = 0; i < nw; ++i) {
          const std::complex<double> measured(coef(0, i), coef(1, i));
          const double err = std::abs(measured - expect(i)) / scale;
          if (err > worst) {
            worst = err;
            const bool command = i < N * kCommandPerTable;
            const int table = command ? i / kCommandPerTable : i - N * kCommandPerTable;
            char buf[200];
            std::snprintf(buf, sizeof buf, "input %s at %g Hz, table %d's %s",
                          real->inputs[static_cast<std::size_t>(k)].name.c_str(), f, table + 1,
                          command ? std::string(kCommandNames[i % kCommandPerTable]).c_str() : "drive");
            where = buf;
          }
        }
      }
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "worst relative difference %.2e", worst);
    add("views agree", worst <= 1e-3, std::string(buf) + (where.empty() ? "" : ", " + where));
  }
  return rep;
}

}  // namespace shakearray
