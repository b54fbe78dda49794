// The input's part that a closed loop's reference explains (identify.hpp,
// project_on_reference): the first stage of the two-stage method.
#include <Eigen/Dense>

#include "shakearray/identify/identify.hpp"

namespace shakearray::identify {

std::vector<double> project_on_reference(const std::vector<double>& u, const std::vector<double>& r, int taps_each_side) {
  if (u.size() != r.size()) throw LabDataError("project_on_reference: the input and the reference differ in length");
  if (taps_each_side < 1) throw LabDataError("project_on_reference: at least one tap each side");
  const auto M = static_cast<std::size_t>(taps_each_side);
  const std::size_t n = u.size(), width = 2 * M + 1;
  if (n <= 4 * M + 1) throw LabDataError("project_on_reference: the record is too short for the projection's length");
  // Normal equations of u[k] = sum_i h_i r[k - i], i = -M..M: R h = c with R the
  // reference's autocorrelation (Toeplitz, R_ab = g(|a - b|), g(l) = sum_k r[k] r[k + l])
  // and c_a = sum_k u[k] r[k - i] over the samples where both are in the record.
  std::vector<double> g(width);
  for (std::size_t l = 0; l < width; ++l) {
    double t = 0.0;
    for (std::size_t k = 0; k + l < n; ++k) t += r[k] * r[k + l];
    g[l] = t;
  }
  Eigen::MatrixXd R(static_cast<Eigen::Index>(width), static_cast<Eigen::Index>(width));
  Eigen::VectorXd c(static_cast<Eigen::Index>(width));
  for (std::size_t a = 0; a < width; ++a) {
    for (std::size_t b = 0; b < width; ++b)
      R(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = g[a > b ? a - b : b - a];
    const long shift = static_cast<long>(a) - static_cast<long>(M);  // i
    double s = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const long j = static_cast<long>(k) - shift;
      if (j >= 0 && j < static_cast<long>(n)) s += u[k] * r[static_cast<std::size_t>(j)];
    }
    c(static_cast<Eigen::Index>(a)) = s;
  }
  const Eigen::VectorXd h = R.ldlt().solve(c);
  if (!h.allFinite()) throw LabDataError("the projection onto the reference is singular: does the reference excite the record?");
  std::vector<double> out(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    double s = 0.0;
    for (std::size_t a = 0; a < width; ++a) {
      const long j = static_cast<long>(k) + static_cast<long>(M) - static_cast<long>(a);  // r[k - i], i = a - M
      if (j >= 0 && j < static_cast<long>(n)) s += h(static_cast<Eigen::Index>(a)) * r[static_cast<std::size_t>(j)];
    }
    out[k] = s;
  }
  return out;
}

}  // namespace shakearray::identify
