#pragma once
// Bounded minimization under inequality constraints, by NLopt (Johnson, "The NLopt
// nonlinear-optimization package", https://github.com/stevengj/nlopt), algorithms by name.
//
// The problem: variables with bounds and a start; one evaluation gives the objective and
// every constraint's value against its limit. A candidate that cannot be evaluated (an
// unstable loop that cannot run, a run that diverges) is an infeasible point, returned as
// Evaluation::failure, never an exception through NLopt.
//
// What NLopt sees:
//   - every variable mapped to [0, 1]: x = lo + u (hi - lo), or on a log scale,
//     x = lo (hi/lo)^u, when Variable::log_scale (both bounds > 0), so that gains of
//     different units and sizes are searched alike; the tolerance rel_tol is then on u (a
//     fraction of each variable's range) and on the objective (relative);
//   - each constraint as its normalized violation v = (value - limit) / s for an upper
//     limit, (limit - value) / s for a lower one, s = |limit| (1 if the limit is 0),
//     feasible where v <= 0;
//   - algorithms that take inequality constraints (LN_COBYLA, GN_ISRES, AUGLAG) get them
//     as such; the others (LN_BOBYQA, LN_SBPLX, GN_DIRECT_L, ...) minimize the penalized
//     f + penalty_weight (1 + |f_0|) sum max(v, 0), f_0 the start's objective;
//   - a failed candidate's objective is 2 |f_max| + 1 + |f_0|, f_max the largest finite
//     objective seen so far (1 + |f_0| if none): finite, worse than anything seen, and the
//     same in every run; a violation is held within +-1e6 (an infinite value would stall
//     the algorithm's model).
// The result is the best point evaluated, whatever NLopt returns: the feasible point of
// least objective, or, if none was feasible, the one of least total violation.
//
// Reproducible: with random_start the start is drawn uniformly in the box from a
// std::mt19937_64 seeded by `seed` (53 bits a coordinate); NLopt's own generator (GN_ISRES)
// is seeded with the same seed (nlopt_srand: one generator for the whole process, so two
// tunings must not run at once in one process). A time budget makes the result depend on
// the machine's speed; an evaluation budget does not.

#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace shakearray::tune {

struct Variable {
  std::string name;
  double initial = 0.0, lower = 0.0, upper = 1.0;
  bool log_scale = false;
};

struct ConstraintValue {
  std::string name;  // "least_damping_ratio"
  double value = 0.0;
  double limit = 0.0;
  bool upper = false;  // true: value <= limit; false: value >= limit
  /// The normalized violation above: > 0 when violated (a NaN value is violated by 1; an
  /// infinite one on the bound's good side is met, -1).
  [[nodiscard]] double violation() const noexcept;
  [[nodiscard]] bool satisfied() const noexcept { return violation() <= 0.0; }
};

struct Evaluation {
  double objective = std::numeric_limits<double>::quiet_NaN();
  std::vector<ConstraintValue> constraints;  // the same names in the same order every call
  std::string failure;                       // not empty: not evaluated, and why
  [[nodiscard]] bool feasible() const noexcept;
  [[nodiscard]] double total_violation() const noexcept;
};

using Objective = std::function<Evaluation(std::span<const double> x)>;

struct OptimizerOptions {
  std::string algorithm = "LN_COBYLA";
  std::string local_algorithm = "LN_BOBYQA";  // AUGLAG's subproblems
  int max_evaluations = 200;                  // >= 1
  double max_time_s = 0.0;                    // 0: none
  double rel_tol = 1e-4;                      // on u and on f, > 0
  bool random_start = false;
  std::uint64_t seed = 1;
  double penalty_weight = 10.0;  // algorithms without constraints
  /// Throws std::invalid_argument naming the field (prefixed by `where`): an algorithm
  /// NLopt does not have (with the known ones), a budget of zero, a bad tolerance.
  void validate(const std::string& where) const;
};

struct TrajectoryPoint {
  int evaluation = 0;      // 1-based
  double objective = 0.0;  // as evaluated (NaN for a failure)
  double best = 0.0;       // best feasible objective so far (NaN before the first)
  bool feasible = false;
};

struct OptimizerResult {
  std::vector<double> x_initial, x;
  Evaluation initial, optimum;  // at the start and at x
  int evaluations = 0;
  std::vector<TrajectoryPoint> trajectory;
  std::string stopped;       // NLopt's result: "XTOL_REACHED", "MAXEVAL_REACHED", ...
  bool constrained = false;  // the algorithm took the constraints (else the penalty)
  [[nodiscard]] bool feasible() const noexcept { return optimum.feasible(); }
};

/// The algorithms this build of NLopt has, by name ("LN_COBYLA", ...), derivative-free and
/// AUGLAG: the ones usable without gradients.
[[nodiscard]] std::vector<std::string> algorithm_names();

/// Minimizes `f` over the box of `vars`, starting at their initial values (or a seeded
/// random point). Throws std::invalid_argument for bad options or variables (bounds not
/// lo < hi, a start outside them, a log scale with a bound <= 0); exceptions from `f`
/// other than the failures it returns end the search and are rethrown.
[[nodiscard]] OptimizerResult minimize(const std::vector<Variable>& vars, const Objective& f,
                                       const OptimizerOptions& options);

}  // namespace shakearray::tune
