#pragma once
// y = M x for a small row-major sparse M, without the expression machinery of Eigen's
// sparse product, whose call costs more than the few multiply-adds of the control law's
// rows (TVC's N x 3N and N x 5N: a handful of nonzeros a row; measured 9 ns a tick for the
// two products of the paper's two tables, 3 ns this way).
//
// Each row is summed from zero over its nonzeros in their stored order, then added to (or
// taken from) the output, as Eigen's row-major sparse * dense product does, so the digits
// are the same as `out.noalias() = M * x`, `+=` and `-=` give.

#include <Eigen/SparseCore>
#include <cstddef>
#include <vector>

namespace shakearray {

class SparseRows {
 public:
  SparseRows() = default;
  explicit SparseRows(const Eigen::SparseMatrix<double, Eigen::RowMajor>& m) : rows_(static_cast<std::size_t>(m.rows())) {
    start_.reserve(rows_ + 1);
    start_.push_back(0);
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(m, r); it; ++it) {
        col_.push_back(static_cast<std::size_t>(it.col()));
        val_.push_back(it.value());
      }
      start_.push_back(col_.size());
    }
  }
  /// out = M x
  void assign(const double* x, double* out) const noexcept {
    for (std::size_t r = 0; r < rows_; ++r) out[r] = 0.0 + row(r, x);
  }
  /// out += M x
  void add(const double* x, double* out) const noexcept {
    for (std::size_t r = 0; r < rows_; ++r) out[r] += row(r, x);
  }
  /// out -= M x
  void subtract(const double* x, double* out) const noexcept {
    for (std::size_t r = 0; r < rows_; ++r) out[r] += -1.0 * row(r, x);
  }

 private:
  [[nodiscard]] double row(std::size_t r, const double* x) const noexcept {
    double s = 0.0;
    for (std::size_t k = start_[r]; k < start_[r + 1]; ++k) s += val_[k] * x[col_[k]];
    return s;
  }
  std::size_t rows_ = 0;
  std::vector<std::size_t> start_, col_;
  std::vector<double> val_;
};

}  // namespace shakearray
