// 09: a fault study: the delta-P sensor of table 1, which FFC's force estimate reads and TVC
// does not, sticks at 10 bar 3 s into the strong motion. The run with the compensator
// fallback (the default) against the run without it, beside the fault-free runs.
//
// Checks: the fault's onset and the fallback are both in the events, the fallback within
// 0.1 s of the onset; with it the run ends ok and tracks better than without it. It does not
// get back to TVC alone's J2: until the fallback can tell a frozen sensor from a still one
// (safety.fallback_frozen_s, 20 ms) and while it ramps out (50 ms), FFC feeds back a force
// from a delta-P three times the true one, a jolt in the strong motion that the J2 keeps. (Python twin: 09_fault_study.py; `shakearray bench
// --suite faults` runs every fault type on every compensator.)
#include <cstdio>
#include <string>

#include "shakearray/experiments/runs/config_run.hpp"

namespace sa = shakearray;

namespace {
sa::SimulationRun run(const char* compensator, bool fault, bool fallback) {
  sa::Config c;
  c.set(std::string("compensator.name=\"") + compensator + "\"");
  c.set("simulate.sensor_noise=true");
  c.set(fallback ? "safety.fallback=true" : "safety.fallback=false");
  if (fault)
    for (const char* s : {"fault.dp.table=1", "fault.dp.sensor=\"delta_p\"", "fault.dp.type=\"stuck\"",
                          "fault.dp.value=1.0e6", "fault.dp.onset_s=3.0"})
      c.set(s);
  return sa::run_simulation(c);
}
double j2(const sa::SimulationRun& r) { return sa::worst_acceleration_nrms_percent(r.metrics); }
}  // namespace

int main() {
  const sa::SimulationRun tvc = run("none", false, true), clean = run("ffc", false, true),
                          with = run("ffc", true, true), without = run("ffc", true, false);
  double onset = -1.0, fell_back = -1.0;
  for (const auto& [name, r] : {std::pair{"TVC alone", &tvc}, {"FFC, no fault", &clean}, {"FFC, fallback", &with},
                                {"FFC, no fallback", &without}}) {
    std::printf("%-19s %s, J2 %.2f %%\n", name, sa::to_string(r->report.status), j2(*r));
    for (const sa::SafetyEvent& e : r->report.events) std::printf("    %s\n", e.describe().c_str());
  }
  for (const sa::SafetyEvent& e : with.report.events) {
    if (e.kind == sa::SafetyEvent::Kind::kFault) onset = e.t_s;
    if (e.kind == sa::SafetyEvent::Kind::kFallback) fell_back = e.t_s;
  }
  const bool ok = onset >= 0.0 && fell_back >= onset && fell_back - onset < 0.1 && !with.stopped() &&
                  (without.stopped() || j2(without) > j2(with));
  std::printf("example 09: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
