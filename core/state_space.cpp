#include "shakearray/core/state_space.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseLU>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace shakearray {

void StateSpace::check_dimensions() const {
  const auto n = static_cast<Eigen::Index>(states.size());
  const auto m = static_cast<Eigen::Index>(inputs.size());
  const auto p = static_cast<Eigen::Index>(outputs.size());
  if (A.rows() != n || A.cols() != n || B.rows() != n || B.cols() != m || C.rows() != p || C.cols() != n ||
      D.rows() != p || D.cols() != m)
    throw std::logic_error("state space: matrix sizes do not match " + std::to_string(n) + " states, " +
                           std::to_string(m) + " inputs, " + std::to_string(p) + " outputs");
}

static Eigen::Index find_signal(const std::vector<Signal>& list, const std::string& name, const char* what) {
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].name == name) return static_cast<Eigen::Index>(i);
  throw std::out_of_range(std::string("state space has no ") + what + " named '" + name + "'");
}

Eigen::Index StateSpace::input_index(const std::string& name) const { return find_signal(inputs, name, "input"); }
Eigen::Index StateSpace::output_index(const std::string& name) const { return find_signal(outputs, name, "output"); }

StateSpace series(const StateSpace& first, const StateSpace& second) {
  first.check_dimensions();
  second.check_dimensions();
  if (first.ny() != second.nu())
    throw std::logic_error("series: " + std::to_string(first.ny()) + " outputs cannot feed " +
                           std::to_string(second.nu()) + " inputs");
  const Eigen::Index n1 = first.nx(), n2 = second.nx();
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = first.A;
  s.A.bottomLeftCorner(n2, n1) = second.B * first.C;
  s.A.bottomRightCorner(n2, n2) = second.A;
  s.B.resize(n1 + n2, first.nu());
  s.B << first.B, second.B * first.D;
  s.C.resize(second.ny(), n1 + n2);
  s.C << second.D * first.C, second.C;
  s.D = second.D * first.D;
  s.states = first.states;
  s.states.insert(s.states.end(), second.states.begin(), second.states.end());
  s.inputs = first.inputs;
  s.outputs = second.outputs;
  return s;
}

StateSpace select_outputs(const StateSpace& sys, std::span<const Eigen::Index> rows) {
  StateSpace s = sys;
  s.C.resize(static_cast<Eigen::Index>(rows.size()), sys.nx());
  s.D.resize(static_cast<Eigen::Index>(rows.size()), sys.nu());
  s.outputs.clear();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    s.C.row(i) = sys.C.row(rows[k]);
    s.D.row(i) = sys.D.row(rows[k]);
    s.outputs.push_back(sys.outputs.at(static_cast<std::size_t>(rows[k])));
  }
  return s;
}

Eigen::VectorXd balancing_scale(const Eigen::MatrixXd& A_in) {
  Eigen::MatrixXd A = A_in;
  const auto n = static_cast<lapack_int>(A.rows());
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(A.rows());
  if (n > 0) {
    lapack_int ilo = 0, ihi = 0;
    if (LAPACKE_dgebal(LAPACK_COL_MAJOR, 'S', n, A.data(), n, &ilo, &ihi, scale.data()) != 0)
      throw std::runtime_error("LAPACK dgebal failed on the loop matrix");
  }
  return scale;
}

DiscreteSystem discretize_zoh(const StateSpace& sys, double T) {
  sys.check_dimensions();
  const Eigen::Index n = sys.nx(), m = sys.nu();
  const Eigen::VectorXd scale = balancing_scale(sys.A);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = scale.cwiseInverse().asDiagonal() * sys.A * scale.asDiagonal() * T;
  M.topRightCorner(n, m) = scale.cwiseInverse().asDiagonal() * sys.B * T;
  const Eigen::MatrixXd E = M.exp();
  DiscreteSystem d;
  d.Phi = scale.asDiagonal() * E.topLeftCorner(n, n) * scale.cwiseInverse().asDiagonal();
  d.Gamma = scale.asDiagonal() * E.topRightCorner(n, m);
  return d;
}

FrequencyEvaluator::FrequencyEvaluator(const StateSpace& sys) {
  sys.check_dimensions();
  const Eigen::VectorXd scale = balancing_scale(sys.A);
  // Balanced: inv(T) A T with T = diag(scale); B and C follow.
  const Eigen::MatrixXd A = scale.cwiseInverse().asDiagonal() * sys.A * scale.asDiagonal();
  const auto sparse = [](const Eigen::MatrixXd& m) -> Eigen::SparseMatrix<std::complex<double>> {
    return m.cast<std::complex<double>>().sparseView(0.0, 0.0);
  };
  B_ = sparse(scale.cwiseInverse().asDiagonal() * sys.B);
  C_ = sparse(sys.C * scale.asDiagonal());
  D_ = sparse(sys.D);
  n_ = A.rows();
  for (Eigen::Index j = 0; j < n_; ++j)
    for (Eigen::Index i = 0; i < n_; ++i)
      if (A(i, j) != 0.0 || i == j) minus_a_.emplace_back(i, j, -A(i, j));
}

Eigen::MatrixXcd FrequencyEvaluator::operator()(double f_hz) const {
  return weighted(f_hz, Eigen::MatrixXcd::Identity(nu(), nu()));
}

Eigen::MatrixXcd FrequencyEvaluator::weighted(double f_hz, const Eigen::MatrixXcd& W) const {
  using cd = std::complex<double>;
  if (W.rows() != nu()) throw std::logic_error("FrequencyEvaluator: input weighting of the wrong size");
  if (n_ == 0) return D_ * W;
  const cd s(0.0, 2.0 * std::numbers::pi * f_hz);
  std::vector<Eigen::Triplet<cd>> t;
  t.reserve(minus_a_.size());
  for (const auto& e : minus_a_) t.emplace_back(e.row(), e.col(), e.row() == e.col() ? s + e.value() : cd(e.value()));
  Eigen::SparseMatrix<cd> M(n_, n_);
  M.setFromTriplets(t.begin(), t.end());
  Eigen::SparseLU<Eigen::SparseMatrix<cd>, Eigen::COLAMDOrdering<int>> lu;
  lu.compute(M);
  if (lu.info() != Eigen::Success) {
    // sI - A singular: s is an eigenvalue (a pole on the imaginary axis at f).
    return Eigen::MatrixXcd::Constant(ny(), W.cols(), cd(std::numeric_limits<double>::quiet_NaN(), 0.0));
  }
  const Eigen::MatrixXcd X = lu.solve(Eigen::MatrixXcd(B_ * W));
  return C_ * X + D_ * W;
}

Eigen::MatrixXcd frequency_response(const StateSpace& sys, double f_hz) { return FrequencyEvaluator(sys)(f_hz); }

Eigen::VectorXcd poles(const StateSpace& sys) {
  sys.check_dimensions();
  if (sys.nx() == 0) return {};
  Eigen::MatrixXd A = sys.A;
  const auto n = static_cast<lapack_int>(A.rows());
  Eigen::VectorXd wr(A.rows()), wi(A.rows());
  const lapack_int info =
      LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, A.data(), n, wr.data(), wi.data(), nullptr, 1, nullptr, 1);
  if (info != 0) throw std::runtime_error("LAPACK dgeev did not converge on the loop matrix");
  Eigen::VectorXcd p(A.rows());
  for (Eigen::Index i = 0; i < A.rows(); ++i) p(i) = {wr(i), wi(i)};
  return p;
}

ModalEvaluator::ModalEvaluator(const StateSpace& sys) {
  sys.check_dimensions();
  D_ = sys.D.cast<std::complex<double>>();
  const Eigen::Index n = sys.nx();
  if (n == 0) {
    CV_.resize(sys.ny(), 0);
    VB_.resize(0, sys.nu());
    return;
  }
  const Eigen::VectorXd scale = balancing_scale(sys.A);
  A_ = scale.cwiseInverse().asDiagonal() * sys.A * scale.asDiagonal();
  B_ = scale.cwiseInverse().asDiagonal() * sys.B;
  C_ = sys.C * scale.asDiagonal();
  // Eigen's real Schur-based solver on the balanced matrix: about three times faster here
  // than the system's LAPACK dgeev with vectors; agrees() checks the result either way.
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(A_);
  if (eig.info() != Eigen::Success) throw std::runtime_error("the eigendecomposition of the loop matrix did not converge");
  lambda_ = eig.eigenvalues();
  const Eigen::MatrixXcd V = eig.eigenvectors();
  const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
  CV_ = C_.cast<std::complex<double>>() * V;
  VB_ = lu.solve(B_.cast<std::complex<double>>());
}

void ModalEvaluator::response(double f_hz, Eigen::MatrixXcd& H) const {
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f_hz);
  H = D_;
  for (Eigen::Index k = 0; k < lambda_.size(); ++k) {
    // 1 / (s - lambda) written out: std::complex division guards against infinities
    // (__divdc3) at several times the cost; s - lambda is finite and nonzero here.
    const double re = -lambda_(k).real(), im = s.imag() - lambda_(k).imag(), d = re * re + im * im;
    const std::complex<double> g(re / d, -im / d);
    for (Eigen::Index j = 0; j < H.cols(); ++j) {
      const std::complex<double> b = g * VB_(k, j);
      for (Eigen::Index i = 0; i < H.rows(); ++i) H(i, j) += CV_(i, k) * b;
    }
  }
}

Eigen::MatrixXcd ModalEvaluator::direct(double f_hz) const {
  if (A_.rows() == 0) return D_;
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f_hz);
  Eigen::MatrixXcd M = -A_.cast<std::complex<double>>();
  M.diagonal().array() += s;
  return C_.cast<std::complex<double>>() * M.partialPivLu().solve(B_.cast<std::complex<double>>()) + D_;
}

bool ModalEvaluator::agrees(std::span<const double> f_hz, double tol) const {
  double scale = 0.0, err = 0.0;
  for (double f : f_hz) {
    const Eigen::MatrixXcd a = direct(f), b = (*this)(f);
    scale = std::max(scale, a.cwiseAbs().maxCoeff());
    err = std::max(err, (a - b).cwiseAbs().maxCoeff());
  }
  return scale > 0.0 && err <= tol * scale;  // false for NaN
}

Eigen::MatrixXcd ModalEvaluator::operator()(double f_hz) const {
  Eigen::MatrixXcd H;
  response(f_hz, H);
  return H;
}

std::vector<double> log_frequencies(double f_lo_hz, double f_hi_hz, int n) {
  if (!(f_lo_hz > 0.0) || !(f_hi_hz > f_lo_hz) || n < 2)
    throw std::invalid_argument("frequency grid needs 0 < f_min_hz < f_max_hz and at least 2 points");
  std::vector<double> f(static_cast<std::size_t>(n));
  const double a = std::log10(f_lo_hz), b = std::log10(f_hi_hz);
  for (int i = 0; i < n; ++i) f[static_cast<std::size_t>(i)] = std::pow(10.0, a + (b - a) * i / (n - 1));
  return f;
}

}  // namespace shakearray

namespace shakearray {

StateSpace close_loop(const StateSpace& plant, const StateSpace& controller, std::span<const Eigen::Index> measured) {
  plant.check_dimensions();
  controller.check_dimensions();
  const auto nm = static_cast<Eigen::Index>(measured.size());
  const Eigen::Index nr = controller.nu() - nm;
  if (nr < 0 || controller.ny() != plant.nu())
    throw std::logic_error("close_loop: controller with " + std::to_string(controller.nu()) + " inputs and " +
                           std::to_string(controller.ny()) + " outputs does not fit a plant with " +
                           std::to_string(plant.nu()) + " inputs and " + std::to_string(nm) + " measurements");
  Eigen::MatrixXd Cm(nm, plant.nx()), Dm(nm, plant.nu());
  for (Eigen::Index k = 0; k < nm; ++k) {
    Cm.row(k) = plant.C.row(measured[static_cast<std::size_t>(k)]);
    Dm.row(k) = plant.D.row(measured[static_cast<std::size_t>(k)]);
  }
  const bool feeds_through = Dm.size() > 0 && Dm.cwiseAbs().maxCoeff() != 0.0;
  const Eigen::Index np = plant.nx(), nc = controller.nx();
  Eigen::MatrixXd Bcr = controller.B.leftCols(nr), Bcy = controller.B.rightCols(nm);
  Eigen::MatrixXd Dcr = controller.D.leftCols(nr), Dcy = controller.D.rightCols(nm);
  // u = K x + Dcr r with K = [Dcy Cm, Cc]
  Eigen::MatrixXd K(plant.nu(), np + nc);
  K << Dcy * Cm, controller.C;
  if (feeds_through) {
    // y_m = Cm x + Dm u: u = (I - Dcy Dm)^-1 (Dcy Cm x + Cc xc + Dcr r), and the controller's
    // state sees y_m with that u.
    const Eigen::MatrixXd I_DD = Eigen::MatrixXd::Identity(plant.nu(), plant.nu()) - Dcy * Dm;
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(I_DD);
    if (!lu.isInvertible())
      throw std::invalid_argument("close_loop: the loop is algebraic (I - D_c D_p is singular): a measured signal "
                                  "feeds through the plant and back through the controller with unit gain");
    K = lu.solve(K);
    Dcr = lu.solve(Dcr);
  }

  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(np + nc, np + nc);
  s.A.topRows(np) = plant.B * K;
  s.A.topLeftCorner(np, np) += plant.A;
  s.A.bottomLeftCorner(nc, np) = Bcy * Cm;
  s.A.bottomRightCorner(nc, nc) = controller.A;
  s.B.resize(np + nc, nr);
  s.B << plant.B * Dcr, Bcr;
  if (feeds_through) {
    s.A.bottomRows(nc) += Bcy * Dm * K;
    s.B.bottomRows(nc) += Bcy * Dm * Dcr;
  }
  s.C = plant.D * K;
  s.C.leftCols(np) += plant.C;
  s.D = plant.D * Dcr;
  s.states = plant.states;
  s.states.insert(s.states.end(), controller.states.begin(), controller.states.end());
  s.inputs.assign(controller.inputs.begin(), controller.inputs.begin() + nr);
  s.outputs = plant.outputs;
  return s;
}

namespace {
StateSpace siso(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, double d) {
  StateSpace s;
  s.A = std::move(A);
  s.B = std::move(B);
  s.C = std::move(C);
  s.D = Eigen::MatrixXd::Constant(1, 1, d);
  for (Eigen::Index i = 0; i < s.A.rows(); ++i) s.states.push_back({"x" + std::to_string(i), "1"});
  s.inputs = {{"u", "1"}};
  s.outputs = {{"y", "1"}};
  return s;
}
}  // namespace

StateSpace first_order(double b1, double b0, double a0) {
  // (b1 s + b0)/(s + a0) = b1 + (b0 - b1 a0)/(s + a0)
  return siso(Eigen::MatrixXd::Constant(1, 1, -a0), Eigen::MatrixXd::Constant(1, 1, 1.0),
              Eigen::MatrixXd::Constant(1, 1, b0 - b1 * a0), b1);
}

StateSpace second_order(double b2, double b1, double b0, double a1, double a0) {
  // Controllable canonical form of b2 + ((b1 - b2 a1) s + (b0 - b2 a0)) / (s^2 + a1 s + a0).
  Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 0.0, 1.0, -a0, -a1;
  B << 0.0, 1.0;
  C << b0 - b2 * a0, b1 - b2 * a1;
  return siso(A, B, C, b2);
}

StateSpace second_order(const SecondOrderParams& p) {
  const double w = 2.0 * 3.14159265358979323846 * p.natural_frequency_hz;
  return second_order(0.0, 0.0, w * w, 2.0 * p.damping_ratio * w, w * w);
}

StateSpace gain(double k) { return siso(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1), Eigen::MatrixXd(1, 0), k); }

StateSpace append(const std::vector<StateSpace>& systems) {
  StateSpace s;
  Eigen::Index n = 0, m = 0, p = 0;
  for (const auto& x : systems) n += x.nx(), m += x.nu(), p += x.ny();
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, m);
  s.C = Eigen::MatrixXd::Zero(p, n);
  s.D = Eigen::MatrixXd::Zero(p, m);
  Eigen::Index i = 0, j = 0, k = 0;
  // A block of no rows or columns is not taken: Eigen's Block of an empty matrix at a
  // nonzero offset is pointer arithmetic on null (a system without states, a gain).
  const auto put = [](Eigen::MatrixXd& into, Eigen::Index r, Eigen::Index c, const Eigen::MatrixXd& b) {
    if (b.rows() > 0 && b.cols() > 0) into.block(r, c, b.rows(), b.cols()) = b;
  };
  for (const auto& x : systems) {
    put(s.A, i, i, x.A);
    put(s.B, i, j, x.B);
    put(s.C, k, i, x.C);
    put(s.D, k, j, x.D);
    s.states.insert(s.states.end(), x.states.begin(), x.states.end());
    s.inputs.insert(s.inputs.end(), x.inputs.begin(), x.inputs.end());
    s.outputs.insert(s.outputs.end(), x.outputs.begin(), x.outputs.end());
    i += x.nx(), j += x.nu(), k += x.ny();
  }
  return s;
}

StateSpace named(StateSpace s, std::vector<Signal> inputs, std::vector<Signal> outputs) {
  if (static_cast<Eigen::Index>(inputs.size()) != s.nu() || static_cast<Eigen::Index>(outputs.size()) != s.ny())
    throw std::logic_error("named: signal lists do not match the system's size");
  s.inputs = std::move(inputs);
  s.outputs = std::move(outputs);
  return s;
}

}  // namespace shakearray
