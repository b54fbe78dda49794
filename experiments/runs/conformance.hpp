#pragma once
// The conformance suite: what every compensator must do, checked for any registered one,
// so that a user's compensator is tested the moment it is registered. For each number of
// tables N (1, 2, 3 by default), on the default configuration with N tables (the lumped
// specimen on all of them):
//   builds          the registry builds it with the given parameters (defaults if none);
//   finite          1000 steps on seeded signals of plausible size give finite corrections;
//   ports           one without the command port writes no command correction;
//   no allocation   step() allocates nothing, counted by the caller's counter (a program
//                   that replaces operator new, as tests/alloc_counter.cpp does); without
//                   one the check is reported as skipped;
//   reset           reset() gives the same run again: two time-view runs (1 s of seeded
//                   noise, core/simulator.hpp, which resets the compensator) log the same
//                   samples, bit for bit, and so do two step sequences around a reset();
//   declared signals  a fresh instance, stepped on the same signals except every one that
//                   required_signals() does not name, gives the same corrections bit for bit
//                   (so a suite may compute once the runs that differ only in what it does
//                   not read: experiments/suite/suite.hpp);
//   views agree     (LTI compensators, realization() given) the time view (step()) and
//                   the frequency view (the realization) agree, on the drive and the command
//                   corrections alike: each input driven alone by
//                   a sine at 1, 5 and 20 Hz for 8 s, the last second fitted by least squares
//                   to a sine, a cosine and a constant, gives the realization's response
//                   within 1e-3 of the largest response of that input (Tustin's frequency
//                   warping at 20 Hz and 4096 Hz is 8e-5).

#include <functional>
#include <string>
#include <vector>

#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct ConformanceCheck {
  std::string name;  // "builds", "finite", "no allocation", "reset", "declared signals", "views agree"
  int n_tables = 0;
  bool passed = false;
  bool skipped = false;
  std::string detail;
};

struct ConformanceReport {
  std::string compensator;
  std::vector<ConformanceCheck> checks;
  /// Every check passed or was skipped.
  [[nodiscard]] bool passed() const noexcept;
  /// One line per check.
  [[nodiscard]] std::string text() const;
};

struct ConformanceOptions {
  std::vector<int> n_tables{1, 2, 3};
  ParamMap params;  // the compensator's parameters (empty: its defaults)
  double sample_rate_hz = 4096.0;
  /// Runs f and returns how many allocations it made; empty: "no allocation" is skipped.
  std::function<long(const std::function<void()>& f)> count_allocations;
};

[[nodiscard]] ConformanceReport check_conformance(const CompensatorRegistry& registry, const std::string& name,
                                                  const ConformanceOptions& options = {});
/// The same checks for a chain of registered compensators, in order, each with its
/// defaults (compensators/framework/chain.hpp).
[[nodiscard]] ConformanceReport check_chain_conformance(const CompensatorRegistry& registry,
                                                        const std::vector<std::string>& names,
                                                        const ConformanceOptions& options = {});
/// The same checks for any compensator `make` builds, reported under `label`.
using ConformanceFactory = std::function<std::unique_ptr<Compensator>(const CompensatorContext&)>;
[[nodiscard]] ConformanceReport check_conformance(const std::string& label, const ConformanceFactory& make,
                                                  const ConformanceOptions& options = {});

}  // namespace shakearray
