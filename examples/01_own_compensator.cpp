// 01: a compensator of your own, in one file: described, registered, chosen by a config
// line, run on El Centro with the specimen, and checked. It feeds the measured
// interaction force, F = M_T a_m - A_p p_m, back to the drive through a plain gain (FFC
// with C(s) = const). Checks: with gain 0 the run is TVC's to the last digit; with the
// default gain it acts; and the conformance suite passes on it.
#include <algorithm>
#include <cstdio>

#include "shakearray/experiments/runs/alloc_counter.hpp"
#include "shakearray/experiments/runs/conformance.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace sa = shakearray;

struct ForceGainParams {
  double gain_per_n = 5e-8;  // drive per newton of interaction force
  // Name, member, unit, limits and help, once: this reads, checks, lists and writes it.
  static const sa::ParamTable<ForceGainParams>& table() {
    static const sa::ParamTable<ForceGainParams> t{
        sa::number("gain_per_n", &ForceGainParams::gain_per_n, "1/N", sa::Range::at_least(0.0), "drive per newton")};
    return t;
  }
};

class ForceGain final : public sa::Compensator {
 public:
  ForceGain(const sa::ModelParams& m, ForceGainParams p) : p_(p), t_(m.tables[0]) {}
  std::string_view name() const noexcept override { return "force_gain"; }
  void reset() noexcept override {}
  void step(const sa::LoopSignals& in, std::span<double> drive) noexcept override {
    for (int i = 0; i < in.n_tables; ++i) {
      const double f = t_.mass_kg * in.get(i, sa::LoopSignal::kMeasuredAcceleration) -
                       t_.piston_area_m2 * in.get(i, sa::LoopSignal::kMeasuredDeltaP);
      drive[static_cast<std::size_t>(i)] = -p_.gain_per_n * f;
    }
  }
  std::vector<std::string> required_signals() const override { return {"measured_acceleration", "measured_delta_p"}; }

 private:
  ForceGainParams p_;
  sa::TableParams t_;
};

int main() {
  sa::registry().add(sa::compensator_entry<ForceGainParams>(
      "force_gain", "interaction force times a gain, fed back to the drive", ForceGainParams::table(),
      [](const ForceGainParams& p, const sa::CompensatorContext& ctx) {
        return std::make_unique<ForceGain>(*ctx.model, p);
      }));
  sa::Config tvc, zero, mine;
  zero.merge_text("[compensator]\nname = \"force_gain\"\ngain_per_n = 0.0\n", "example");
  mine.merge_text("[compensator]\nname = \"force_gain\"\n", "example");  // the config line
  double e[3];
  sa::RunStatus status[3];
  int k = 0;
  for (const sa::Config* c : {&tvc, &zero, &mine}) {
    const sa::SimulationRun r = sa::run_simulation(*c);
    e[k] = r.metrics.tables[0].acceleration.nrms_error_percent;
    status[k++] = r.report.status;
  }
  std::printf("table 1 acceleration NRMS error: TVC %.4f %%, gain 0 %.4f %%, gain %g: %.4f %%\n", e[0], e[1],
              ForceGainParams{}.gain_per_n, e[2]);
  // The conformance suite, as the test suite runs it on every built-in, with the package's
  // allocation counter (ShakeArray::alloc_counter) for its "no allocation" check.
  sa::ConformanceOptions opt;
  opt.count_allocations = sa::allocations_during;
  const sa::ConformanceReport conf = sa::check_conformance(sa::registry(), "force_gain", opt);
  std::printf("%s", conf.text().c_str());
  const bool ok = status[1] == sa::RunStatus::kOk && status[2] == sa::RunStatus::kOk && e[1] == e[0] && e[2] != e[0] &&
                  conf.passed() && std::all_of(conf.checks.begin(), conf.checks.end(), [](const sa::ConformanceCheck& c) {
                    return c.name != "no allocation" || !c.skipped;  // the counter ran
                  });
  std::printf("%s\n", ok ? "example 01: ok" : "example 01: FAILED");
  return ok ? 0 : 1;
}
