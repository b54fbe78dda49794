#include "shakearray/tune/optimizer.hpp"

#include <nlopt.h>

#include <cmath>
#include <exception>
#include <random>

#include "shakearray/core/suggest.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray::tune {

double ConstraintValue::violation() const noexcept {
  if (std::isnan(value)) return 1.0;
  // An infinite margin (a loop with no crossover: a black-box table without feedback) meets
  // its lower bound; an infinite value past the bound's side violates it.
  if (std::isinf(value)) return (upper ? value < 0.0 : value > 0.0) ? -1.0 : 1.0;
  const double s = limit != 0.0 ? std::abs(limit) : 1.0;
  return std::clamp(upper ? (value - limit) / s : (limit - value) / s, -1e6, 1e6);
}

bool Evaluation::feasible() const noexcept {
  if (!failure.empty() || !std::isfinite(objective)) return false;
  for (const ConstraintValue& c : constraints)
    if (!c.satisfied()) return false;
  return true;
}

double Evaluation::total_violation() const noexcept {
  double v = failure.empty() ? 0.0 : 1.0;
  for (const ConstraintValue& c : constraints) v += std::max(c.violation(), 0.0);
  return v;
}

namespace {

// Derivative-free algorithms (and AUGLAG, which wraps one): what a tuning without
// gradients can use.
bool derivative_free(const std::string& n) {
  return n.rfind("LN_", 0) == 0 || n.rfind("GN_", 0) == 0 || n == "AUGLAG" || n == "AUGLAG_EQ";
}

nlopt_algorithm algorithm_named(const std::string& name, const std::string& field) {
  const std::vector<std::string> known = algorithm_names();
  for (const std::string& k : known)
    if (k == name) return nlopt_algorithm_from_string(name.c_str());
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  throw std::invalid_argument(field + " = \"" + name + "\" is not an NLopt algorithm usable without gradients" +
                              did_you_mean(name, known) + " (known: " + list + ")");
}

struct Search {
  const std::vector<Variable>* vars = nullptr;
  const Objective* f = nullptr;
  const OptimizerOptions* options = nullptr;
  nlopt_opt opt = nullptr;
  bool penalize = false;
  double f0_scale = 1.0, worst_finite = -std::numeric_limits<double>::infinity();
  std::vector<double> x_buf;
  // The last evaluation, for the constraint callbacks NLopt calls at the same point.
  std::vector<double> last_u;
  Evaluation last;
  // The best point so far.
  std::vector<double> best_x;
  Evaluation best;
  bool have_best = false;
  std::vector<TrajectoryPoint> trajectory;
  std::exception_ptr error;

  void to_x(const double* u) {
    const auto& v = *vars;
    x_buf.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double t = std::clamp(u[i], 0.0, 1.0);
      x_buf[i] = v[i].log_scale ? v[i].lower * std::pow(v[i].upper / v[i].lower, t)
                                : v[i].lower + t * (v[i].upper - v[i].lower);
    }
  }

  // Evaluates at u unless it is the last point evaluated.
  const Evaluation& at(const double* u) {
    const std::size_t n = vars->size();
    if (!trajectory.empty() && std::equal(u, u + n, last_u.begin())) return last;
    last_u.assign(u, u + n);
    to_x(u);
    last = (*f)(x_buf);
    if (!last.failure.empty()) last.objective = std::numeric_limits<double>::quiet_NaN();
    const bool ok = last.feasible();
    bool better = false;
    if (!have_best)
      better = true;
    else if (ok)
      better = !best.feasible() || last.objective < best.objective;
    else if (!best.feasible())
      better = last.total_violation() < best.total_violation();
    if (better) best = last, best_x = x_buf, have_best = true;
    if (std::isfinite(last.objective)) worst_finite = std::max(worst_finite, last.objective);
    TrajectoryPoint p;
    p.evaluation = static_cast<int>(trajectory.size()) + 1;
    p.objective = last.objective;
    p.best = best.feasible() ? best.objective : std::numeric_limits<double>::quiet_NaN();
    p.feasible = ok;
    trajectory.push_back(p);
    return last;
  }

  double objective_for_nlopt(const Evaluation& e) const {
    double y = e.objective;
    if (!std::isfinite(y)) y = std::isfinite(worst_finite) ? 2.0 * std::abs(worst_finite) + f0_scale : f0_scale;
    if (penalize) y += options->penalty_weight * f0_scale * e.total_violation();
    return y;
  }
};

double objective_cb(unsigned, const double* u, double*, void* data) {
  auto* s = static_cast<Search*>(data);
  try {
    return s->objective_for_nlopt(s->at(u));
  } catch (...) {
    s->error = std::current_exception();
    nlopt_force_stop(s->opt);
    return HUGE_VAL;
  }
}

struct ConstraintData {
  Search* search;
  std::size_t index;
};

double constraint_cb(unsigned, const double* u, double*, void* data) {
  auto* c = static_cast<ConstraintData*>(data);
  try {
    const Evaluation& e = c->search->at(u);
    if (c->index < e.constraints.size()) return e.constraints[c->index].violation();
    return e.failure.empty() ? 0.0 : 1.0;  // the failure "constraint"
  } catch (...) {
    c->search->error = std::current_exception();
    nlopt_force_stop(c->search->opt);
    return HUGE_VAL;
  }
}

std::string result_name(nlopt_result r) {
  const char* s = nlopt_result_to_string(r);
  return s ? s : "UNKNOWN";
}

// 53 random bits as a double in [0, 1): the same numbers from every standard library.
double unit_random(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

}  // namespace

std::vector<std::string> algorithm_names() {
  std::vector<std::string> out;
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const char* s = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
    if (s && derivative_free(s)) out.emplace_back(s);
  }
  return out;
}

void OptimizerOptions::validate(const std::string& where) const {
  (void)algorithm_named(algorithm, check::qualified(where, "algorithm"));
  if (algorithm.rfind("AUGLAG", 0) == 0) {
    (void)algorithm_named(local_algorithm, check::qualified(where, "local_algorithm"));
    if (local_algorithm.rfind("LN_", 0) != 0)
      throw std::invalid_argument(check::qualified(where, "local_algorithm") + " = \"" + local_algorithm +
                                  "\" must be a local derivative-free algorithm (LN_...) for AUGLAG");
  }
  if (max_evaluations < 1)
    throw std::invalid_argument(check::qualified(where, "max_evaluations") + " = " + std::to_string(max_evaluations) +
                                " must be >= 1 (a budget of zero tunes nothing)");
  check::non_negative(where, "max_time_s", max_time_s);
  if (!(rel_tol > 0.0 && rel_tol < 1.0)) check::fail(where, "rel_tol", rel_tol, "must be in (0, 1)");
  check::non_negative(where, "penalty_weight", penalty_weight);
}

OptimizerResult minimize(const std::vector<Variable>& vars, const Objective& f, const OptimizerOptions& options) {
  options.validate("tune");
  if (vars.empty()) throw std::invalid_argument("tune: no parameters to tune");
  for (const Variable& v : vars) {
    if (!(std::isfinite(v.lower) && std::isfinite(v.upper) && v.lower < v.upper))
      throw std::invalid_argument("tune parameter " + v.name + ": bounds [" + check::format_value(v.lower) + ", " +
                                  check::format_value(v.upper) + "] must be finite with lower < upper");
    if (v.log_scale && !(v.lower > 0.0))
      throw std::invalid_argument("tune parameter " + v.name + ": a log scale needs bounds > 0");
    if (!options.random_start && !(v.initial >= v.lower && v.initial <= v.upper))
      throw std::invalid_argument("tune parameter " + v.name + ": start " + check::format_value(v.initial) +
                                  " is outside its bounds [" + check::format_value(v.lower) + ", " +
                                  check::format_value(v.upper) + "]");
  }
  const auto n = static_cast<unsigned>(vars.size());
  std::vector<double> u0(n);
  std::mt19937_64 gen(options.seed);
  for (unsigned i = 0; i < n; ++i) {
    const Variable& v = vars[i];
    if (options.random_start)
      u0[i] = unit_random(gen);
    else
      u0[i] = v.log_scale ? std::log(v.initial / v.lower) / std::log(v.upper / v.lower)
                          : (v.initial - v.lower) / (v.upper - v.lower);
  }

  Search s;
  s.vars = &vars;
  s.f = &f;
  s.options = &options;
  OptimizerResult out;
  s.to_x(u0.data());
  out.x_initial = s.x_buf;
  out.initial = s.at(u0.data());  // evaluation 1, the start
  s.f0_scale = 1.0 + (std::isfinite(out.initial.objective) ? std::abs(out.initial.objective) : 0.0);

  nlopt_srand(static_cast<unsigned long>(options.seed));
  s.opt = nlopt_create(algorithm_named(options.algorithm, "tune.algorithm"), n);
  if (!s.opt) throw std::runtime_error("NLopt could not create " + options.algorithm);
  struct Free {
    nlopt_opt o;
    ~Free() { nlopt_destroy(o); }
  } free_opt{s.opt};
  nlopt_opt local = nullptr;
  struct FreeLocal {
    nlopt_opt* o;
    ~FreeLocal() {
      if (*o) nlopt_destroy(*o);
    }
  } free_local{&local};
  const std::vector<double> lo(n, 0.0), hi(n, 1.0);
  nlopt_set_lower_bounds(s.opt, lo.data());
  nlopt_set_upper_bounds(s.opt, hi.data());
  nlopt_set_xtol_abs1(s.opt, options.rel_tol);
  nlopt_set_ftol_rel(s.opt, options.rel_tol);
  nlopt_set_maxeval(s.opt, options.max_evaluations);
  if (options.max_time_s > 0.0) nlopt_set_maxtime(s.opt, options.max_time_s);
  const std::vector<double> step(n, 0.1);
  nlopt_set_initial_step(s.opt, step.data());
  if (options.algorithm.rfind("AUGLAG", 0) == 0) {
    local = nlopt_create(algorithm_named(options.local_algorithm, "tune.local_algorithm"), n);
    nlopt_set_xtol_abs1(local, options.rel_tol);
    nlopt_set_ftol_rel(local, options.rel_tol);
    nlopt_set_initial_step(local, step.data());
    nlopt_set_local_optimizer(s.opt, local);
  }
  nlopt_set_min_objective(s.opt, objective_cb, &s);

  // The constraints (and one for a failed evaluation), if the algorithm takes them.
  std::vector<ConstraintData> cdata;
  cdata.reserve(out.initial.constraints.size() + 1);
  bool constrained = true;
  for (std::size_t k = 0; k <= out.initial.constraints.size(); ++k) {
    cdata.push_back({&s, k});
    if (nlopt_add_inequality_constraint(s.opt, constraint_cb, &cdata.back(), 0.0) != NLOPT_SUCCESS) {
      constrained = false;
      nlopt_remove_inequality_constraints(s.opt);
      break;
    }
  }
  s.penalize = !constrained;
  out.constrained = constrained;

  double fmin = 0.0;
  std::vector<double> u = u0;
  const nlopt_result r = options.max_evaluations > 1 ? nlopt_optimize(s.opt, u.data(), &fmin) : NLOPT_MAXEVAL_REACHED;
  if (s.error) std::rethrow_exception(s.error);
  out.stopped = result_name(r);
  out.x = s.best_x;
  out.optimum = s.best;
  out.evaluations = static_cast<int>(s.trajectory.size());
  out.trajectory = std::move(s.trajectory);
  return out;
}

}  // namespace shakearray::tune
