#include "shakearray/core/lti_table.hpp"

#include <lapacke.h>
#include <matio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::vector<double> trimmed(const std::vector<double>& p) {
  std::size_t k = 0;
  while (k + 1 < p.size() && p[k] == 0.0) ++k;
  return {p.begin() + static_cast<std::ptrdiff_t>(k), p.end()};
}

std::vector<double> multiply(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) return {};
  std::vector<double> c(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  return c;
}

std::vector<double> add(std::vector<double> a, std::vector<double> b) {
  if (a.size() < b.size()) a.swap(b);
  const std::size_t off = a.size() - b.size();
  for (std::size_t j = 0; j < b.size(); ++j) a[off + j] += b[j];
  return a;
}

std::string table_name(int i) { return "table" + std::to_string(i + 1); }
}  // namespace

std::complex<double> TransferFunction::at(std::complex<double> s) const {
  auto horner = [&](const std::vector<double>& p) {
    std::complex<double> v = 0.0;
    for (double c : p) v = v * s + c;
    return v;
  };
  return horner(num) / horner(den);
}

int TransferFunction::relative_degree() const {
  return static_cast<int>(trimmed(den).size()) - static_cast<int>(trimmed(num).size());
}

Eigen::VectorXcd TransferFunction::poles() const {
  const std::vector<double> d = trimmed(den);
  const auto n = static_cast<Eigen::Index>(d.size()) - 1;
  if (n <= 0) return {};
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) C(0, j) = -d[static_cast<std::size_t>(j + 1)] / d[0];
  for (Eigen::Index i = 1; i < n; ++i) C(i, i - 1) = 1.0;
  StateSpace s;
  s.A = C;
  s.B.resize(n, 0);
  s.C.resize(0, n);
  s.D.resize(0, 0);
  s.states.resize(static_cast<std::size_t>(n));
  return shakearray::poles(s);
}

StateSpace TransferFunction::realize(const std::string& prefix) const {
  const std::vector<double> d = trimmed(den);
  std::vector<double> b = trimmed(num);
  const auto n = static_cast<Eigen::Index>(d.size()) - 1;
  // Pad the numerator to n + 1 coefficients and make den monic.
  b.insert(b.begin(), static_cast<std::size_t>(n + 1) - b.size(), 0.0);
  const double lead = d[0];
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, 1);
  s.C = Eigen::MatrixXd::Zero(1, n);
  s.D = Eigen::MatrixXd::Constant(1, 1, b[0] / lead);
  // Observable canonical form: x1' = -a1 x1 + x2 + (b1 - a1 b0) u, ..., y = x1 + b0 u.
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ai = d[static_cast<std::size_t>(i + 1)] / lead;
    s.A(i, 0) = -ai;
    if (i + 1 < n) s.A(i, i + 1) = 1.0;
    s.B(i, 0) = b[static_cast<std::size_t>(i + 1)] / lead - ai * b[0] / lead;
  }
  if (n > 0) s.C(0, 0) = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) s.states.push_back({prefix + ".x" + std::to_string(i + 1), ""});
  s.inputs = {{"u", ""}};
  s.outputs = {{"y", ""}};
  return s;
}

void TransferFunction::validate(const std::string& key, int min_relative_degree, bool stable) const {
  if (num.empty() || den.empty()) throw std::invalid_argument(key + ": a transfer function needs num and den");
  for (double c : num)
    if (!std::isfinite(c)) throw std::invalid_argument(key + ".num has a non-finite coefficient");
  for (double c : den)
    if (!std::isfinite(c)) throw std::invalid_argument(key + ".den has a non-finite coefficient");
  const std::vector<double> d = trimmed(den);
  if (d[0] == 0.0) throw std::invalid_argument(key + ".den is zero");
  const int rd = relative_degree();
  if (rd < 0)
    throw std::invalid_argument(key + " has more zeros (" + std::to_string(trimmed(num).size() - 1) + ") than poles (" +
                                std::to_string(d.size() - 1) + "): it is not realizable");
  if (rd < min_relative_degree)
    throw std::invalid_argument(key + " has " + std::to_string(d.size() - 1) + " pole(s) and " +
                                std::to_string(trimmed(num).size() - 1) + " zero(s): a table's displacement must fall "
                                "at least as 1/s^" + std::to_string(min_relative_degree) +
                                " (at least " + std::to_string(min_relative_degree) +
                                " more poles than zeros), so that its velocity and acceleration are finite");
  if (stable)
    for (const auto& p : poles())
      if (!(p.real() < -1e-9 * std::abs(p)))
        throw std::invalid_argument(key + " has a pole at " + check::format_value(p.real()) +
                                    (p.imag() != 0.0 ? (p.imag() > 0 ? " + " : " - ") +
                                                           check::format_value(std::abs(p.imag())) + "j"
                                                     : std::string()) +
                                    " rad/s, not in the left half-plane: a table model must be stable");
}

TransferFunction TransferFunction::from_roots(double gain, const std::vector<Pair>& pole_pairs,
                                              const std::vector<double>& real_poles_hz,
                                              const std::vector<Pair>& zero_pairs,
                                              const std::vector<double>& real_zeros_hz) {
  TransferFunction t{{gain}, {1.0}};
  for (const Pair& p : pole_pairs) {
    const double w = kTwoPi * p.frequency_hz;
    t.num = multiply(t.num, {w * w});
    t.den = multiply(t.den, {1.0, 2.0 * p.damping_ratio * w, w * w});
  }
  for (double f : real_poles_hz) {
    const double w = kTwoPi * f;
    t.num = multiply(t.num, {w});
    t.den = multiply(t.den, {1.0, w});
  }
  for (const Pair& p : zero_pairs) {
    const double w = kTwoPi * p.frequency_hz;
    t.num = multiply(t.num, {1.0, 2.0 * p.damping_ratio * w, w * w});
    t.den = multiply(t.den, {w * w});
  }
  for (double f : real_zeros_hz) {
    const double w = kTwoPi * f;
    t.num = multiply(t.num, {1.0, w});
    t.den = multiply(t.den, {w});
  }
  return t;
}

TransferFunction operator*(const TransferFunction& a, const TransferFunction& b) {
  return {multiply(a.num, b.num), multiply(a.den, b.den)};
}

TransferFunction feedback(const TransferFunction& a, const TransferFunction& b) {
  // a / (1 + a b) = na db / (da db + na nb)
  return {multiply(a.num, b.den), add(multiply(a.den, b.den), multiply(a.num, b.num))};
}

TransferFunction pade_delay(double tau, int order) {
  if (order <= 0 || tau == 0.0) return {{1.0}, {1.0}};
  // c_k = (2n - k)! n! / ((2n)! k! (n - k)!), num = sum c_k (-s tau)^k, den = sum c_k (s tau)^k.
  const int n = order;
  std::vector<double> c(static_cast<std::size_t>(n + 1));
  c[0] = 1.0;
  for (int k = 1; k <= n; ++k)
    c[static_cast<std::size_t>(k)] = c[static_cast<std::size_t>(k - 1)] * static_cast<double>(n - k + 1) /
                                     (static_cast<double>(k) * static_cast<double>(2 * n - k + 1));
  TransferFunction t;
  t.num.assign(static_cast<std::size_t>(n + 1), 0.0);
  t.den.assign(static_cast<std::size_t>(n + 1), 0.0);
  for (int k = 0; k <= n; ++k) {
    const double v = c[static_cast<std::size_t>(k)] * std::pow(tau, k);
    t.num[static_cast<std::size_t>(n - k)] = (k % 2 ? -v : v);
    t.den[static_cast<std::size_t>(n - k)] = v;
  }
  return t;
}

TransferFunction ServoActuator::transfer() const {
  const double c_e = 2.0 * specimen_damping_ratio * std::sqrt(specimen_stiffness_n_per_m * specimen_mass_kg);
  const TransferFunction Gs{{a1_beta0}, {1.0, beta1_per_s, beta2_per_s2}};
  const TransferFunction Ga{{1.0}, {1.0, a3_per_s}};
  const TransferFunction Ge{{1.0}, {specimen_mass_kg, c_e, specimen_stiffness_n_per_m}};
  const TransferFunction G0 = feedback(Ga * Ge, TransferFunction{{a2, 0.0}, {1.0}});
  return TransferFunction{{gain}, {1.0}} * feedback(Gs * G0, TransferFunction{{1.0}, {1.0}});
}

void ServoActuator::validate(const std::string& where) const {
  const std::pair<const char*, double> pos[] = {{"a1_beta0", a1_beta0},
                                                {"a2", a2},
                                                {"a3_per_s", a3_per_s},
                                                {"beta1_per_s", beta1_per_s},
                                                {"beta2_per_s2", beta2_per_s2},
                                                {"specimen_mass_kg", specimen_mass_kg},
                                                {"specimen_stiffness_n_per_m", specimen_stiffness_n_per_m}};
  for (const auto& kv : pos)
    if (!(kv.second > 0.0) || !std::isfinite(kv.second))
      throw std::invalid_argument(where + "." + kv.first + " = " + check::format_value(kv.second) + " must be > 0");
  if (!(gain > 0.0) || !std::isfinite(gain))
    throw std::invalid_argument(where + ".gain = " + check::format_value(gain) + " must be > 0");
  if (!(specimen_damping_ratio >= 0.0 && specimen_damping_ratio < 1.0))
    throw std::invalid_argument(where + ".specimen_damping_ratio = " + check::format_value(specimen_damping_ratio) +
                                " must be in [0, 1)");
}

void LtiTables::validate(int n_tables) const {
  sys.check_dimensions();
  const int N = this->n_tables();
  if (N != n_tables)
    throw std::invalid_argument("the " + model + " table model has " + std::to_string(N) + " table(s), but array.tables = " +
                                std::to_string(n_tables));
  const Eigen::Index inputs = static_cast<Eigen::Index>(N) * (coupled ? 2 : 1);
  if (sys.nu() != inputs)
    throw std::invalid_argument("the " + model + " table model has " + std::to_string(sys.nu()) + " input(s), expected " +
                                std::to_string(inputs) + " (one command per table" +
                                (coupled ? ", then one specimen force per table)" : ")"));
  if (displacement.size() != static_cast<std::size_t>(N) || velocity.size() != displacement.size() ||
      acceleration.size() != displacement.size())
    throw std::invalid_argument("the " + model + " table model names no displacement output for every table");
  if (!sys.A.allFinite() || !sys.B.allFinite() || !sys.C.allFinite() || !sys.D.allFinite())
    throw std::invalid_argument("the " + model + " table model has a non-finite matrix entry");
  if (delay_pade_order < 0 || delay_pade_order > 20)
    throw std::invalid_argument("table.delay_pade_order = " + std::to_string(delay_pade_order) + " must be in [0, 20]");
  for (int i = 0; i < N; ++i) {
    const double d = delay_s[static_cast<std::size_t>(i)];
    if (!(d >= 0.0) || !std::isfinite(d) || d > 1.0)
      throw std::invalid_argument("table delay_s = " + check::format_value(d) + " (" + table_name(i) +
                                  ") must be in [0, 1] s");
    const Eigen::Index r = displacement[static_cast<std::size_t>(i)];
    if (r < 0 || r >= sys.ny()) throw std::invalid_argument(table_name(i) + ": no displacement output");
    // Relative degree >= 2 from every input: D = 0 and C B = 0 on the displacement row.
    const double scale = std::max(1e-300, sys.C.row(r).norm()) * std::max(1e-300, sys.B.norm());
    if (sys.D.row(r).cwiseAbs().maxCoeff() != 0.0 || (sys.C.row(r) * sys.B).cwiseAbs().maxCoeff() > 1e-10 * scale)
      throw std::invalid_argument(table_name(i) + ".displacement of the " + model +
                                  " table model feeds through or rises at once with a step of an input: a table's "
                                  "displacement must fall at least as 1/s^2 (relative degree >= 2)");
  }
  Eigen::Index next = 0;
  for (const StateBlock& b : blocks) {
    if (b.offset != next) throw std::logic_error("LtiTables: the blocks must partition the states in order");
    next += b.size;
  }
  if (next != sys.nx()) throw std::logic_error("LtiTables: the blocks must partition the states in order");
  // Stability of the model on its own (marginal poles of an acceleration command's
  // integrators allowed: they are the command's, outside every loop).
  for (const auto& p : shakearray::poles(sys)) {
    const bool integrator = command == TableCommand::kAcceleration && std::abs(p) <= 1e-9;
    if (!integrator && !(p.real() < -1e-9 * std::abs(p)))
      throw std::invalid_argument("the " + model + " table model is unstable on its own: a pole at " +
                                  check::format_value(p.real()) + (p.imag() >= 0 ? " + " : " - ") +
                                  check::format_value(std::abs(p.imag())) + "j rad/s");
  }
}

LtiTables lti_tables(const std::string& model, const std::vector<TransferTable>& tables, int pade_order) {
  const bool controlled = model == "controlled";
  std::vector<StateSpace> blocks;
  bool coupled = false;
  for (const TransferTable& t : tables) coupled |= t.has_compliance();
  LtiTables out;
  out.model = model;
  out.coupled = coupled;
  out.delay_pade_order = pade_order;
  const auto N = static_cast<int>(tables.size());
  // Each table: inputs [command, force], output displacement.
  std::vector<StateSpace> per;
  for (int i = 0; i < N; ++i) {
    const TransferTable& t = tables[static_cast<std::size_t>(i)];
    const std::string tn = table_name(i);
    const char* what = controlled ? ".plant" : ".transfer";
    t.motion.validate("table" + std::string(what), controlled ? 1 : 2, !controlled);
    if (t.has_compliance()) t.compliance.validate("table.compliance", 2, true);
    const StateSpace g = t.motion.realize(tn + (controlled ? ".plant" : ".motion"));
    const StateSpace c = t.has_compliance() ? t.compliance.realize(tn + ".compliance") : StateSpace{};
    // P: x = g u + c f, states [g; c].
    const Eigen::Index ng = g.nx(), nc = c.nx();
    StateSpace p;
    p.A = Eigen::MatrixXd::Zero(ng + nc, ng + nc);
    p.A.topLeftCorner(ng, ng) = g.A;
    p.B = Eigen::MatrixXd::Zero(ng + nc, 2);
    p.B.block(0, 0, ng, 1) = g.B;
    p.C = Eigen::MatrixXd::Zero(1, ng + nc);
    p.C.leftCols(ng) = g.C;
    p.D = Eigen::MatrixXd::Zero(1, 2);
    p.D(0, 0) = g.D(0, 0);
    p.states = g.states;
    if (nc > 0) {
      p.A.bottomRightCorner(nc, nc) = c.A;
      p.B.block(ng, 1, nc, 1) = c.B;
      p.C.rightCols(nc) = c.C;
      p.D(0, 1) = c.D(0, 0);
      p.states.insert(p.states.end(), c.states.begin(), c.states.end());
    }
    if (controlled) {
      // u = Cfb (F c - x): states [P; F; Cfb], inputs [c, f].
      t.feedback.validate("table.feedback", 0, false);
      t.feedforward.validate("table.feedforward", 0, false);
      const StateSpace F = t.feedforward.realize(tn + ".feedforward"), K = t.feedback.realize(tn + ".feedback");
      if (p.D.cwiseAbs().maxCoeff() != 0.0)
        throw std::invalid_argument("table.plant must be strictly proper (more poles than zeros) under a controller");
      const Eigen::Index np = p.nx(), nf = F.nx(), nk = K.nx();
      StateSpace q;
      q.A = Eigen::MatrixXd::Zero(np + nf + nk, np + nf + nk);
      q.B = Eigen::MatrixXd::Zero(np + nf + nk, 2);
      // e = Cf xf + Df c - Cp xp;  u = Ck xk + Dk e
      const double Df = F.D(0, 0), Dk = K.D(0, 0);
      const Eigen::VectorXd bu = p.B.col(0), bf = p.B.col(1);
      q.A.block(0, 0, np, np) = p.A - Dk * bu * p.C;
      q.A.block(0, np, np, nf) = Dk * bu * F.C;
      q.A.block(0, np + nf, np, nk) = bu * K.C;
      q.B.block(0, 0, np, 1) = Dk * Df * bu;
      q.B.block(0, 1, np, 1) = bf;
      q.A.block(np, np, nf, nf) = F.A;
      q.B.block(np, 0, nf, 1) = F.B;
      q.A.block(np + nf, 0, nk, np) = -K.B * p.C;
      q.A.block(np + nf, np, nk, nf) = K.B * F.C;
      q.A.block(np + nf, np + nf, nk, nk) = K.A;
      q.B.block(np + nf, 0, nk, 1) = Df * K.B;
      q.C = Eigen::MatrixXd::Zero(1, np + nf + nk);
      q.C.leftCols(np) = p.C;
      q.D = Eigen::MatrixXd::Zero(1, 2);
      q.states = p.states;
      q.states.insert(q.states.end(), F.states.begin(), F.states.end());
      q.states.insert(q.states.end(), K.states.begin(), K.states.end());
      p = std::move(q);
    }
    p.inputs = {{tn + ".command", "m"}, {tn + ".specimen_force", "N"}};
    p.outputs = {{tn + ".displacement", "m"}};
    per.push_back(std::move(p));
  }
  // Assemble: commands first, then forces.
  Eigen::Index nx = 0;
  for (const StateSpace& p : per) nx += p.nx();
  StateSpace& s = out.sys;
  s.A = Eigen::MatrixXd::Zero(nx, nx);
  s.B = Eigen::MatrixXd::Zero(nx, N * (coupled ? 2 : 1));
  s.C = Eigen::MatrixXd::Zero(N, nx);
  s.D = Eigen::MatrixXd::Zero(N, s.B.cols());
  Eigen::Index off = 0;
  for (int i = 0; i < N; ++i) {
    const StateSpace& p = per[static_cast<std::size_t>(i)];
    s.A.block(off, off, p.nx(), p.nx()) = p.A;
    s.B.block(off, i, p.nx(), 1) = p.B.col(0);
    if (coupled) s.B.block(off, N + i, p.nx(), 1) = p.B.col(1);
    s.C.block(i, off, 1, p.nx()) = p.C;
    s.D(i, i) = p.D(0, 0);
    s.states.insert(s.states.end(), p.states.begin(), p.states.end());
    out.blocks.push_back({off, p.nx()});
    out.command_block.push_back(i);
    off += p.nx();
  }
  for (int i = 0; i < N; ++i) s.inputs.push_back(per[static_cast<std::size_t>(i)].inputs[0]);
  if (coupled)
    for (int i = 0; i < N; ++i) s.inputs.push_back(per[static_cast<std::size_t>(i)].inputs[1]);
  for (int i = 0; i < N; ++i) {
    s.outputs.push_back(per[static_cast<std::size_t>(i)].outputs[0]);
    out.displacement.push_back(i);
    out.velocity.push_back(-1);
    out.acceleration.push_back(-1);
    out.delay_s.push_back(tables[static_cast<std::size_t>(i)].delay_s);
  }
  out.validate(N);
  return out;
}

namespace {
// The entries of one column that share the denominator `den` (monic, trimmed), realized
// once: controllable canonical form x_k' = x_{k+1}, x_n' = u - sum a_m x_{n-m+1}, each
// entry's row y_i = sum (b_m - b_0 a_m) x_{n-m+1}, its states scaled by w^{k-1} with w the
// geometric mean of the roots' magnitudes, so that A's entries are of the order of w rather
// than of the polynomial's coefficients (the ZOH's exponential stays well scaled).
struct ColumnGroup {
  std::vector<double> den;
  std::vector<std::size_t> rows;             // output (table) of each numerator
  std::vector<std::vector<double>> nums;     // padded to den's size
};

StateSpace realize_group(const ColumnGroup& g, std::size_t n_outputs, const std::string& prefix) {
  const auto n = static_cast<Eigen::Index>(g.den.size()) - 1;
  const double w = std::pow(std::abs(g.den.back()), 1.0 / static_cast<double>(n));
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, 1);
  s.C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_outputs), n);
  s.D = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_outputs), 1);
  // z_k = x_k / w^{k-1}: z_k' = w z_{k+1}; z_n' = (u - sum_m a_m w^{n-m} z_{n-m+1}) / w^{n-1}.
  for (Eigen::Index k = 0; k + 1 < n; ++k) s.A(k, k + 1) = w;
  for (Eigen::Index m = 1; m <= n; ++m)
    s.A(n - 1, n - m) = -g.den[static_cast<std::size_t>(m)] * std::pow(w, static_cast<double>(1 - m));
  s.B(n - 1, 0) = std::pow(w, static_cast<double>(1 - n));
  for (std::size_t e = 0; e < g.rows.size(); ++e) {
    const std::vector<double>& b = g.nums[e];
    const auto r = static_cast<Eigen::Index>(g.rows[e]);
    for (Eigen::Index m = 1; m <= n; ++m)
      s.C(r, n - m) = (b[static_cast<std::size_t>(m)] - b[0] * g.den[static_cast<std::size_t>(m)]) *
                      std::pow(w, static_cast<double>(n - m));
    s.D(r, 0) = b[0];
  }
  for (Eigen::Index k = 0; k < n; ++k) s.states.push_back({prefix + ".x" + std::to_string(k + 1), ""});
  return s;
}
}  // namespace

std::string transfer_matrix_key(int i, int j) {
  return "table.h" + std::to_string(i + 1) + "_" + std::to_string(j + 1);
}

LtiTables lti_tables_from_matrix(const std::vector<std::vector<TransferFunction>>& H, double delay_s, int pade_order) {
  const auto N = static_cast<int>(H.size());
  if (N == 0) throw std::invalid_argument("the transfer matrix has no entry");
  for (const auto& row : H)
    if (static_cast<int>(row.size()) != N)
      throw std::invalid_argument("the transfer matrix must be square (one row and one column per table)");
  LtiTables out;
  out.model = "transfer_matrix";
  out.delay_pade_order = pade_order;
  StateSpace& s = out.sys;
  std::vector<StateSpace> parts;
  for (int j = 0; j < N; ++j) {
    std::vector<ColumnGroup> groups;
    for (int i = 0; i < N; ++i) {
      const TransferFunction& h = H[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const std::string key = transfer_matrix_key(i, j);
      if (h.num.empty()) {
        if (i == j) throw std::invalid_argument("[" + key + "] is missing: every table's own entry must be given");
        continue;
      }
      h.validate("[" + key + "]", 2, true);
      std::vector<double> den = trimmed(h.den), num = trimmed(h.num);
      const double lead = den[0];
      for (double& x : den) x /= lead;
      for (double& x : num) x /= lead;
      if (std::all_of(num.begin(), num.end(), [](double x) { return x == 0.0; })) {
        if (i == j) throw std::invalid_argument("[" + key + "] is zero: every table must move with its own command");
        continue;
      }
      num.insert(num.begin(), den.size() - num.size(), 0.0);
      auto g = std::find_if(groups.begin(), groups.end(), [&](const ColumnGroup& c) { return c.den == den; });
      if (g == groups.end()) {
        groups.push_back({den, {}, {}});
        g = std::prev(groups.end());
      }
      g->rows.push_back(static_cast<std::size_t>(i));
      g->nums.push_back(std::move(num));
    }
    // The column's groups side by side: one block, driven by table j's command.
    const Eigen::Index offset = s.A.rows();
    for (std::size_t k = 0; k < groups.size(); ++k) {
      const StateSpace p = realize_group(groups[k], static_cast<std::size_t>(N),
                                         table_name(j) + ".column" + (groups.size() > 1 ? "." + std::to_string(k + 1) : ""));
      const Eigen::Index n0 = s.A.rows(), n = p.nx();
      s.A.conservativeResize(n0 + n, n0 + n);
      s.A.bottomRows(n).setZero();
      s.A.rightCols(n).setZero();
      s.A.bottomRightCorner(n, n) = p.A;
      s.B.conservativeResize(n0 + n, N);
      if (n0 == 0) s.B.setZero();
      s.B.bottomRows(n).setZero();
      s.B.block(n0, j, n, 1) = p.B;
      s.C.conservativeResize(N, n0 + n);
      if (n0 == 0) s.C.setZero();
      s.C.rightCols(n) = p.C;
      s.states.insert(s.states.end(), p.states.begin(), p.states.end());
    }
    out.blocks.push_back({offset, s.A.rows() - offset});
    out.command_block.push_back(j);
  }
  s.D = Eigen::MatrixXd::Zero(N, N);
  for (int i = 0; i < N; ++i) {
    s.inputs.push_back({table_name(i) + ".command", "m"});
    s.outputs.push_back({table_name(i) + ".displacement", "m"});
    out.displacement.push_back(i);
    out.velocity.push_back(-1);
    out.acceleration.push_back(-1);
    out.delay_s.push_back(delay_s);
  }
  out.validate(N);
  return out;
}

LtiTables lti_tables_from_state_space(StateSpace sys, const std::vector<std::string>& inputs, TableCommand command,
                                      std::vector<double> delay_s, int pade_order) {
  sys.check_dimensions();
  const auto N = static_cast<int>(inputs.size());
  LtiTables out;
  out.model = "state_space";
  out.command = command;
  out.delay_pade_order = pade_order;
  if (delay_s.size() == 1 && N > 1) delay_s.assign(static_cast<std::size_t>(N), delay_s[0]);
  out.delay_s = std::move(delay_s);
  if (out.delay_s.size() != static_cast<std::size_t>(N))
    throw std::invalid_argument("table.state_space.delay_s has " + std::to_string(out.delay_s.size()) +
                                " entries for " + std::to_string(N) + " tables");
  // The commands, in table order, as the only inputs.
  StateSpace s = sys;
  s.B.resize(sys.nx(), N);
  s.D.resize(sys.ny(), N);
  s.inputs.clear();
  for (int i = 0; i < N; ++i) {
    Eigen::Index k = -1;
    try {
      k = sys.input_index(inputs[static_cast<std::size_t>(i)]);
    } catch (const std::out_of_range&) {
      std::string known;
      for (const Signal& x : sys.inputs) known += (known.empty() ? "" : ", ") + x.name;
      throw std::invalid_argument("table.state_space.inputs: the state space has no input '" +
                                  inputs[static_cast<std::size_t>(i)] + "' (it has " + known + ")");
    }
    s.B.col(i) = sys.B.col(k);
    s.D.col(i) = sys.D.col(k);
    s.inputs.push_back({table_name(i) + ".command", command == TableCommand::kDisplacement ? "m" : "m/s^2"});
  }
  auto find = [&](const std::string& name) -> Eigen::Index {
    for (std::size_t j = 0; j < s.outputs.size(); ++j)
      if (s.outputs[j].name == name) return static_cast<Eigen::Index>(j);
    return -1;
  };
  for (int i = 0; i < N; ++i) {
    const std::string tn = table_name(i);
    const Eigen::Index d = find(tn + ".displacement");
    if (d < 0)
      throw std::invalid_argument("table.state_space: no output named '" + tn +
                                  ".displacement' (each table's displacement is required)");
    out.displacement.push_back(d);
    out.velocity.push_back(find(tn + ".velocity"));
    out.acceleration.push_back(find(tn + ".acceleration"));
  }
  out.sys = std::move(s);
  out.blocks = {{0, out.sys.nx()}};
  out.command_block.assign(static_cast<std::size_t>(N), 0);
  out.validate(N);
  return out;
}

namespace {
Eigen::MatrixXd json_matrix(const nlohmann::json& j, const std::string& key, const std::string& path) {
  if (!j.contains(key) || !j[key].is_array()) throw std::invalid_argument(path + ": no matrix '" + key + "'");
  const nlohmann::json& m = j[key];
  const auto rows = static_cast<Eigen::Index>(m.size());
  const Eigen::Index cols = rows > 0 && m[0].is_array() ? static_cast<Eigen::Index>(m[0].size()) : 0;
  Eigen::MatrixXd out(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const nlohmann::json& r = m[static_cast<std::size_t>(i)];
    if (!r.is_array() || static_cast<Eigen::Index>(r.size()) != cols)
      throw std::invalid_argument(path + ": matrix '" + key + "' is not rectangular");
    for (Eigen::Index k = 0; k < cols; ++k) {
      if (!r[static_cast<std::size_t>(k)].is_number())
        throw std::invalid_argument(path + ": matrix '" + key + "' has an entry that is not a number");
      out(i, k) = r[static_cast<std::size_t>(k)].get<double>();
    }
  }
  return out;
}

std::vector<Signal> json_signals(const nlohmann::json& j, const std::string& key, const std::string& path,
                                 Eigen::Index n, const char* fallback) {
  std::vector<Signal> out;
  if (j.contains(key) && j[key].is_array()) {
    for (const auto& s : j[key]) {
      if (s.is_string())
        out.push_back({s.get<std::string>(), ""});
      else if (s.is_object() && s.contains("name") && s["name"].is_string())
        out.push_back({s["name"].get<std::string>(), s.value("unit", std::string())});
      else
        throw std::invalid_argument(path + ": '" + key + "' holds an entry that is neither a name nor {name, unit}");
    }
  } else {
    for (Eigen::Index i = 0; i < n; ++i) out.push_back({std::string(fallback) + std::to_string(i + 1), ""});
  }
  return out;
}

// A regular file of a sane size only (a device or a FIFO would be read forever): its size.
std::uintmax_t state_space_file_size(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::invalid_argument("table.state_space.file '" + path + "' does not exist or is not a regular file");
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (bytes > (std::uintmax_t{256} << 20))
    throw std::invalid_argument("table.state_space.file '" + path + "' is larger than 256 MB: not a state space");
  return bytes;
}
}  // namespace

StateSpace read_state_space_json(const std::string& path) {
  (void)state_space_file_size(path);
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("table.state_space.file '" + path + "' cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("table.state_space.file '" + path + "' is not JSON: " + std::string(e.what()));
  }
  if (!j.is_object()) throw std::invalid_argument("table.state_space.file '" + path + "' is not a JSON object");
  StateSpace s;
  s.A = json_matrix(j, "A", path);
  s.B = json_matrix(j, "B", path);
  s.C = json_matrix(j, "C", path);
  s.D = json_matrix(j, "D", path);
  s.states = json_signals(j, "states", path, s.A.rows(), "x");
  s.inputs = json_signals(j, "inputs", path, s.B.cols(), "u");
  s.outputs = json_signals(j, "outputs", path, s.C.rows(), "y");
  try {
    s.check_dimensions();
  } catch (const std::logic_error&) {
    throw std::invalid_argument("table.state_space.file '" + path + "': the sizes disagree: A is " +
                                std::to_string(s.A.rows()) + "x" + std::to_string(s.A.cols()) + ", B " +
                                std::to_string(s.B.rows()) + "x" + std::to_string(s.B.cols()) + ", C " +
                                std::to_string(s.C.rows()) + "x" + std::to_string(s.C.cols()) + ", D " +
                                std::to_string(s.D.rows()) + "x" + std::to_string(s.D.cols()) + ", with " +
                                std::to_string(s.states.size()) + " states, " + std::to_string(s.inputs.size()) +
                                " inputs and " + std::to_string(s.outputs.size()) + " outputs named");
  }
  return s;
}

namespace {
Eigen::MatrixXd mat_matrix(mat_t* mat, const char* name, const std::string& path, std::uintmax_t file_bytes,
                           bool required) {
  matvar_t* info = Mat_VarReadInfo(mat, name);
  if (!info) {
    if (required) throw std::invalid_argument("table.state_space.file '" + path + "' has no variable " + name);
    return {};
  }
  struct Free {
    matvar_t* v;
    ~Free() { Mat_VarFree(v); }
  } guard{info};
  if (info->rank != 2 || info->isComplex || info->class_type != MAT_C_DOUBLE)
    throw std::invalid_argument("table.state_space.file '" + path + "': " + name +
                                " must be a real double matrix");
  const std::size_t rows = info->dims[0], cols = info->dims[1];
  // Before any allocation: no more values than a compressed file of this size could hold.
  if (rows > 100000 || cols > 100000 || static_cast<double>(rows) * static_cast<double>(cols) * 8.0 >
                                           1000.0 * static_cast<double>(file_bytes) + 4096.0)
    throw std::invalid_argument("table.state_space.file '" + path + "': " + name + " claims " + std::to_string(rows) +
                                "x" + std::to_string(cols) + " values, more than the file could hold");
  matvar_t* v = Mat_VarRead(mat, name);
  if (!v || !v->data || v->data_type != MAT_T_DOUBLE ||
      v->nbytes < rows * cols * sizeof(double)) {
    if (v) Mat_VarFree(v);
    throw std::invalid_argument("table.state_space.file '" + path + "': " + name + " cannot be read (damaged?)");
  }
  Eigen::MatrixXd m = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(v->data),
                                                        static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  Mat_VarFree(v);
  return m;
}
}  // namespace

StateSpace read_state_space_mat(const std::string& path) {
  const std::uintmax_t bytes = state_space_file_size(path);
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (!mat) throw std::invalid_argument("table.state_space.file '" + path + "' is not a MATLAB .mat file");
  struct Close {
    mat_t* m;
    ~Close() { Mat_Close(m); }
  } guard{mat};
  StateSpace s;
  s.A = mat_matrix(mat, "A", path, bytes, true);
  s.B = mat_matrix(mat, "B", path, bytes, true);
  s.C = mat_matrix(mat, "C", path, bytes, true);
  s.D = mat_matrix(mat, "D", path, bytes, false);
  if (s.D.size() == 0) s.D = Eigen::MatrixXd::Zero(s.C.rows(), s.B.cols());
  for (Eigen::Index i = 0; i < s.A.rows(); ++i) s.states.push_back({"x" + std::to_string(i + 1), ""});
  for (Eigen::Index i = 0; i < s.B.cols(); ++i) s.inputs.push_back({table_name(static_cast<int>(i)) + ".command", ""});
  for (Eigen::Index i = 0; i < s.C.rows(); ++i)
    s.outputs.push_back({table_name(static_cast<int>(i)) + ".displacement", "m"});
  if (s.A.rows() != s.A.cols() || s.B.rows() != s.A.rows() || s.C.cols() != s.A.rows() || s.D.rows() != s.C.rows() ||
      s.D.cols() != s.B.cols())
    throw std::invalid_argument("table.state_space.file '" + path + "': the sizes disagree: A is " +
                                std::to_string(s.A.rows()) + "x" + std::to_string(s.A.cols()) + ", B " +
                                std::to_string(s.B.rows()) + "x" + std::to_string(s.B.cols()) + ", C " +
                                std::to_string(s.C.rows()) + "x" + std::to_string(s.C.cols()) + ", D " +
                                std::to_string(s.D.rows()) + "x" + std::to_string(s.D.cols()));
  return s;
}

}  // namespace shakearray
