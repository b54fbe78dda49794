// The order the data support (identify.hpp, choose_order).
#include <cmath>
#include <limits>
#include <string>

#include "shakearray/identify/identify.hpp"

namespace shakearray::identify {

FitResult choose_order(const std::function<FitResult(int)>& fit, int max_order, const std::string& criterion) {
  if (max_order < 1) throw LabDataError("identify.max_order = " + std::to_string(max_order) + " must be at least 1");
  if (criterion != "bic" && criterion != "aic")
    throw LabDataError("identify.order_criterion '" + criterion + "' is not one of bic, aic");
  std::vector<OrderTried> tried;
  FitResult best;
  double best_score = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= max_order; ++k) {
    OrderTried t;
    t.order = k;
    FitResult r;
    try {
      r = fit(k);
    } catch (const LabDataError& e) {
      t.note = e.what();
      tried.push_back(t);
      continue;
    }
    t.parameters = r.solve.values.size();
    t.residuals = r.solve.residuals;
    t.rss = 2.0 * r.solve.cost;
    t.converged = r.solve.converged;
    t.fit_percent = r.outputs.empty() ? 0.0 : r.outputs[0].fit_percent;
    const double n = static_cast<double>(t.residuals), p = static_cast<double>(t.parameters);
    if (t.residuals > t.parameters && t.rss > 0.0) {
      t.criterion = n * std::log(t.rss / n) + (criterion == "bic" ? p * std::log(n) : 2.0 * p);
    } else {
      t.criterion = std::numeric_limits<double>::quiet_NaN();
      t.note = "no residual left to score";
    }
    if (!t.converged && t.note.empty()) t.note = "did not converge (" + r.solve.termination + ")";
    // An order with a parameter the data cannot pin down is more than they support.
    for (const FitParameter& fp : r.parameters)
      if (!fp.identifiable && t.note.empty()) t.note = fp.name + " is not identifiable (" + fp.note + ")";
    if (t.note.empty() && t.criterion < best_score) {
      best_score = t.criterion;
      best = std::move(r);
    }
    tried.push_back(t);
  }
  if (!std::isfinite(best_score)) {
    std::string why;
    for (const OrderTried& t : tried) why += "; order " + std::to_string(t.order) + ": " + t.note;
    throw LabDataError("identify.order = \"auto\": no order from 1 to " + std::to_string(max_order) + " converged" + why);
  }
  best.orders_tried = tried;
  best.order_criterion = criterion;
  return best;
}

}  // namespace shakearray::identify
