#include "shakearray/core/zoh_step.hpp"

#include <lapacke.h>

#include <cmath>
#include <stdexcept>

namespace shakearray {

ZohStep::ZohStep(const StateSpace& sys, double T_s, std::span<const StateBlock> blocks,
                 std::span<const int> input_block, Form form) {
  sys.check_dimensions();
  const Eigen::Index n = sys.nx(), m = sys.nu();
  const DiscreteSystem d = discretize_zoh(sys, T_s);
  phi_ = d.Phi;
  gamma_ = d.Gamma;
  if (static_cast<Eigen::Index>(input_block.size()) != m)
    throw std::logic_error("ZohStep: one block per input expected");
  Eigen::Index next = 0;
  for (const StateBlock& b : blocks) {
    if (b.offset != next) throw std::logic_error("ZohStep: the blocks must partition the states in order");
    next += b.size;
  }
  if (next != n) throw std::logic_error("ZohStep: the blocks must partition the states in order");
  for (int b : input_block)
    if (b < 0 || b >= static_cast<int>(blocks.size()))
      throw std::logic_error("ZohStep: an input's block is out of range");
  dense_ = DenseKernel(phi_, gamma_);
  if (form == Form::kDense || n == 0) return;

  // Cost of the two forms, in multiply-adds per step.
  const double dense_cost = static_cast<double>(n) * static_cast<double>(n + m);
  double block_cost = 0.0;
  for (const StateBlock& b : blocks) block_cost += static_cast<double>(b.size) * static_cast<double>(b.size + 1);
  if (block_cost >= 0.5 * dense_cost) return;

  // [Phi_0 Gamma_0]: the plant without its ties between blocks, block by block.
  std::vector<Block> bl(blocks.size());
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    bl[b].offset = blocks[b].offset;
    bl[b].size = blocks[b].size;
  }
  for (Eigen::Index j = 0; j < m; ++j)
    bl[static_cast<std::size_t>(input_block[static_cast<std::size_t>(j)])].inputs.push_back(j);
  for (Block& b : bl) {
    StateSpace part;
    part.A = sys.A.block(b.offset, b.offset, b.size, b.size);
    part.B.resize(b.size, static_cast<Eigen::Index>(b.inputs.size()));
    for (std::size_t k = 0; k < b.inputs.size(); ++k)
      part.B.col(static_cast<Eigen::Index>(k)) = sys.B.block(b.offset, b.inputs[k], b.size, 1);
    part.C.resize(0, b.size);
    part.D.resize(0, part.B.cols());
    part.states.resize(static_cast<std::size_t>(b.size));
    part.inputs.resize(b.inputs.size());
    const DiscreteSystem d0 = discretize_zoh(part, T_s);
    b.phi = d0.Phi;
    b.gamma = d0.Gamma;
  }
  Eigen::MatrixXd E(n, n + m);
  E << phi_, gamma_;
  for (const Block& b : bl) {
    E.block(b.offset, b.offset, b.size, b.size) -= b.phi;
    for (std::size_t k = 0; k < b.inputs.size(); ++k)
      E.block(b.offset, n + b.inputs[k], b.size, 1) -= b.gamma.col(static_cast<Eigen::Index>(k));
  }
  // The SVD on the balanced system: x = T x_b, so E acts as inv(T) E diag(T, I).
  const Eigen::VectorXd t = balancing_scale(sys.A);
  Eigen::VectorXd col_scale(n + m);
  col_scale << t, Eigen::VectorXd::Ones(m);
  const Eigen::MatrixXd Eb = t.cwiseInverse().asDiagonal() * E * col_scale.asDiagonal();
  Eigen::MatrixXd Fb(n, n + m);
  Fb << t.cwiseInverse().asDiagonal() * phi_ * t.asDiagonal(), t.cwiseInverse().asDiagonal() * gamma_;
  // ||Fb||_2 from below, by power iteration on Fb^T Fb (a lower value keeps more rank).
  Eigen::VectorXd v = Eigen::VectorXd::Ones(n + m).normalized();
  double norm = 0.0;
  for (int it = 0; it < 50; ++it) {
    const Eigen::VectorXd w = Fb.transpose() * (Fb * v);
    const double len = w.norm();
    if (!(len > 0.0)) break;
    norm = std::sqrt(len);
    v = w / len;
  }
  // LAPACK dgesvd (QR iteration): Eigen 3.4's BDCSVD fails an index assertion on these
  // matrices (many exact zeros) and returns NaN without it.
  Eigen::MatrixXd work = Eb, U(n, std::min(n, n + m)), VT(std::min(n, n + m), n + m);
  Eigen::VectorXd s(std::min(n, n + m)), superb(std::max<Eigen::Index>(1, std::min(n, n + m)));
  const auto rows = static_cast<lapack_int>(n), cols = static_cast<lapack_int>(n + m);
  if (LAPACKE_dgesvd(LAPACK_COL_MAJOR, 'S', 'S', rows, cols, work.data(), rows, s.data(), U.data(), rows, VT.data(),
                     static_cast<lapack_int>(VT.rows()), superb.data()) != 0)
    return;  // no SVD: the dense product
  Eigen::Index r = 0;
  while (r < s.size() && s(r) > kRankTolerance * norm) ++r;
  if (block_cost + static_cast<double>(r) * static_cast<double>(2 * n + m) >= 0.5 * dense_cost) return;

  structured_ = true;
  dense_ = DenseKernel();
  blocks_ = std::move(bl);
  left_ = t.asDiagonal() * U.leftCols(r) * s.head(r).asDiagonal();
  const Eigen::MatrixXd Rt = VT.topRows(r) * col_scale.cwiseInverse().asDiagonal();
  right_x_ = Rt.leftCols(n);
  right_u_ = Rt.rightCols(m);
  w_.setZero(r);
}

void ZohStep::apply(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd* out) const noexcept {
  if (!structured_) {
    dense_.apply(x, u, out);
    return;
  }
  for (const Block& b : blocks_) {
    auto o = out->segment(b.offset, b.size);
    o.noalias() = b.phi * x.segment(b.offset, b.size);
    for (std::size_t k = 0; k < b.inputs.size(); ++k) o += b.gamma.col(static_cast<Eigen::Index>(k)) * u(b.inputs[k]);
  }
  if (left_.cols() == 0) return;
  w_.noalias() = right_x_ * x;
  w_.noalias() += right_u_ * u;
  out->noalias() += left_ * w_;
}

}  // namespace shakearray
