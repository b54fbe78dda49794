#pragma once
// One zero-order-hold step of a linear plant, x <- Phi x + Gamma u (Phi = e^{A T},
// Gamma = int_0^T e^{A t} dt B), stored so that the step stays cheap for a large array.
//
// An N-table plant is N per-table blocks of states tied through the specimen's block, and
// the ties are few entries of A (the specimen's forces on the tables, the tables' motion
// in the specimen's equations). With A_0 = A without those ties (block diagonal), [Phi_0
// Gamma_0] = e^{[A_0 B; 0 0] T} is block diagonal, and what the ties add,
//   E = [Phi Gamma] - [Phi_0 Gamma_0],
// has very low numerical rank (4 for the lumped specimen at 4096 Hz, whatever N), because
// the ties have rank at most four times the specimen's DOFs and one period is short. E is
// kept as a truncated SVD (on the balanced system, LAPACK dgesvd), dropping singular
// values below kRankTolerance ||[Phi Gamma]||_2: an error below the rounding bound,
// n u ||Phi|| (u = 1.1e-16), of the dense product it replaces. The step is then the
// per-block products plus L (R^T [x; u]), O(n (b + r)) in place of O(n^2).
//
// Where that is not cheaper by half (small N: the paper's two tables; a specimen tied to
// every state), the step is the dense product of Phi and Gamma as computed, by the SIMD
// kernel of dense_kernel.hpp.
//
// Phi and Gamma are computed as in discretize_zoh (balanced, matrix exponential).

#include <Eigen/Dense>
#include <span>
#include <vector>

#include "shakearray/core/dense_kernel.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray {

/// A run of consecutive states [offset, offset + size).
struct StateBlock {
  Eigen::Index offset = 0, size = 0;
};

class ZohStep {
 public:
  enum class Form { kAuto, kDense };
  static constexpr double kRankTolerance = 1e-15;

  ZohStep() = default;
  /// `blocks` partition the states in order; `input_block[j]` is the block input j drives.
  ZohStep(const StateSpace& sys, double T_s, std::span<const StateBlock> blocks, std::span<const int> input_block,
          Form form = Form::kAuto);

  /// out = Phi x + Gamma u; `out` must not be `x`. Allocates nothing.
  void apply(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd* out) const noexcept;

  [[nodiscard]] const Eigen::MatrixXd& phi() const noexcept { return phi_; }
  [[nodiscard]] const Eigen::MatrixXd& gamma() const noexcept { return gamma_; }
  [[nodiscard]] bool structured() const noexcept { return structured_; }
  /// Rank of the tie term E (structured form only).
  [[nodiscard]] Eigen::Index tie_rank() const noexcept { return left_.cols(); }

 private:
  struct Block {
    Eigen::Index offset = 0, size = 0;
    std::vector<Eigen::Index> inputs;
    Eigen::MatrixXd phi, gamma;  // size x size, size x inputs.size()
  };
  Eigen::MatrixXd phi_, gamma_;
  DenseKernel dense_;  // [Phi Gamma], the dense form's product
  bool structured_ = false;
  std::vector<Block> blocks_;
  Eigen::MatrixXd left_;               // n x r: L
  Eigen::MatrixXd right_x_, right_u_;  // r x n, r x m: R^T
  mutable Eigen::VectorXd w_;          // r, scratch of apply (one ZohStep per simulator)
};

}  // namespace shakearray
