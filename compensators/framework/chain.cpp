#include "shakearray/compensators/framework/chain.hpp"

#include <algorithm>
#include <stdexcept>

#include "shakearray/core/loop_signals.hpp"

namespace shakearray {

namespace {

constexpr LoopSignal kReferenceSignals[kCommandPerTable] = {
    LoopSignal::kReferenceAcceleration, LoopSignal::kReferenceVelocity, LoopSignal::kReferenceDisplacement};

// A linear system from the loop signals s (N x kLoopSignalsPerTable) to the corrections w
// (3N command values, then N drive values), as the chain composes it.
struct Lti {
  Eigen::MatrixXd A, B, C, D;
};

// H: what the corrections so far add to the loop signals a member sees (chain.hpp).
Eigen::MatrixXd signal_ties(int N, const Eigen::MatrixXd& K_ref) {
  const Eigen::Index nS = static_cast<Eigen::Index>(N) * kLoopSignalsPerTable, nW = 4 * static_cast<Eigen::Index>(N);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nS, nW);
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < kCommandPerTable; ++k)
      H(static_cast<Eigen::Index>(loop_signal_index(i, kReferenceSignals[k])), kCommandPerTable * i + k) = 1.0;
    const auto tvc = static_cast<Eigen::Index>(loop_signal_index(i, LoopSignal::kTvcDrive));
    H.block(tvc, 0, 1, 3 * N) = K_ref.row(i);
    H(tvc, 3 * N + i) = 1.0;
  }
  return H;
}

// acc followed by a member (A_k, B_k, C_k, D_k) whose inputs are P s_k and whose outputs add
// M y to w: s_k = s + H w_acc.
Lti then(const Lti& acc, const Eigen::MatrixXd& Ak, const Eigen::MatrixXd& Bk, const Eigen::MatrixXd& Ck,
         const Eigen::MatrixXd& Dk, const Eigen::MatrixXd& P, const Eigen::MatrixXd& M, const Eigen::MatrixXd& H) {
  const Eigen::Index na = acc.A.rows(), nk = Ak.rows(), nS = acc.D.cols();
  const Eigen::MatrixXd PH = P * H;
  const Eigen::MatrixXd in_x = PH * acc.C;                                             // u_k from x_acc
  const Eigen::MatrixXd in_s = P * (Eigen::MatrixXd::Identity(nS, nS) + H * acc.D);  // u_k from s
  Lti out;
  out.A = Eigen::MatrixXd::Zero(na + nk, na + nk);
  out.A.topLeftCorner(na, na) = acc.A;
  out.A.bottomLeftCorner(nk, na) = Bk * in_x;
  out.A.bottomRightCorner(nk, nk) = Ak;
  out.B.resize(na + nk, nS);
  out.B << acc.B, Bk * in_s;
  out.C.resize(acc.C.rows(), na + nk);
  out.C << acc.C + M * Dk * in_x, M * Ck;
  out.D = acc.D + M * Dk * in_s;
  return out;
}

// The output map of a member: output j to w (its port and table).
Eigen::MatrixXd output_map(int N, std::span<const std::size_t> tables, std::span<const int> ports) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(4 * N, static_cast<Eigen::Index>(tables.size()));
  for (std::size_t j = 0; j < tables.size(); ++j) {
    const auto t = static_cast<Eigen::Index>(tables[j]);
    const int port = ports.empty() ? 0 : ports[j];
    M(port == 0 ? 3 * N + t : kCommandPerTable * t + port - 1, static_cast<Eigen::Index>(j)) = 1.0;
  }
  return M;
}

Eigen::MatrixXd input_map(int N, std::span<const std::size_t> indices) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(indices.size()), N * kLoopSignalsPerTable);
  for (std::size_t k = 0; k < indices.size(); ++k)
    P(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(indices[k])) = 1.0;
  return P;
}

// The loop signals a composed system reads (a nonzero column of B or D), in order.
std::vector<std::size_t> used_inputs(const Lti& s) {
  std::vector<std::size_t> used;
  for (Eigen::Index j = 0; j < s.D.cols(); ++j)
    if ((s.B.rows() > 0 && s.B.col(j).cwiseAbs().maxCoeff() != 0.0) || s.D.col(j).cwiseAbs().maxCoeff() != 0.0)
      used.push_back(static_cast<std::size_t>(j));
  return used;
}

// The outputs it keeps: every drive, the commands when a member shapes them.
std::vector<Eigen::Index> kept_outputs(int N, bool commands) {
  std::vector<Eigen::Index> rows;
  if (commands)
    for (Eigen::Index r = 0; r < 3 * N; ++r) rows.push_back(r);
  for (Eigen::Index r = 3 * N; r < 4 * N; ++r) rows.push_back(r);
  return rows;
}

}  // namespace

CompensatorChain::CompensatorChain(std::vector<std::unique_ptr<Compensator>> members, const ModelParams& model)
    : members_(std::move(members)), N_(model.n_tables()) {
  if (members_.empty()) throw std::invalid_argument("a compensator chain needs at least one member");
  for (const auto& m : members_)
    if (!m) throw std::invalid_argument("a compensator chain's member is missing");
  K_ref_ = loop_signal_layout(N_, model.control_gains()).tvc_reference;
  for (const auto& m : members_) {
    name_ += (name_.empty() ? "" : "+") + std::string(m->name());
    ports_ |= m->ports();
  }
  const auto N = static_cast<std::size_t>(N_);
  signals_.assign(N * kLoopSignalsPerTable, 0.0);
  cmd_.assign(N * kCommandPerTable, 0.0);
  acc_cmd_ = cmd_;
  drv_.assign(N, 0.0);
  acc_drv_ = drv_;

  lti_ = std::all_of(members_.begin(), members_.end(),
                     [](const auto& m) { return m->realization() && m->discrete_realization().Ad; });
  if (!lti_) return;
  const Eigen::MatrixXd H = signal_ties(N_, K_ref_);
  const Eigen::Index nS = static_cast<Eigen::Index>(N) * kLoopSignalsPerTable;
  const auto empty = [&] {
    return Lti{Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, nS), Eigen::MatrixXd(4 * N_, 0), Eigen::MatrixXd::Zero(4 * N_, nS)};
  };
  Lti c = empty(), d = empty();
  for (const auto& m : members_) {
    const StateSpace& r = *m->realization();
    std::vector<std::size_t> in, tab;
    std::vector<int> port;
    for (const Signal& s : r.inputs) in.push_back(loop_signal_index(s.name));
    for (const Signal& s : r.outputs) {
      const auto [t, sig] = split_table_signal(s.name);
      tab.push_back(static_cast<std::size_t>(t));
      port.push_back(std::max(0, output_port(sig)));  // another name: the drive, as the loop takes it
    }
    c = then(c, r.A, r.B, r.C, r.D, input_map(N_, in), output_map(N_, tab, port), H);
    const DiscreteRealization dr = m->discrete_realization();
    d = then(d, *dr.Ad, *dr.Bd, *dr.Cd, *dr.Dd, input_map(N_, dr.input_indices),
             output_map(N_, dr.output_tables, dr.output_ports), H);
  }
  const std::vector<Eigen::Index> rows = kept_outputs(N_, (ports_ & kCommandPort) != 0);
  // The continuous realization, named, reading only the signals it uses.
  {
    const std::vector<std::size_t> used = used_inputs(c);
    continuous_.A = c.A;
    continuous_.B.resize(c.A.rows(), static_cast<Eigen::Index>(used.size()));
    continuous_.D.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(used.size()));
    continuous_.C.resize(static_cast<Eigen::Index>(rows.size()), c.A.rows());
    for (std::size_t k = 0; k < used.size(); ++k) {
      const auto j = static_cast<Eigen::Index>(used[k]);
      continuous_.B.col(static_cast<Eigen::Index>(k)) = c.B.col(j);
      for (std::size_t r = 0; r < rows.size(); ++r) continuous_.D(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = c.D(rows[r], j);
      const int t = static_cast<int>(used[k]) / kLoopSignalsPerTable, s = static_cast<int>(used[k]) % kLoopSignalsPerTable;
      continuous_.inputs.push_back({"table" + std::to_string(t + 1) + "." + std::string(kLoopSignalNames[s]), ""});
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
      continuous_.C.row(static_cast<Eigen::Index>(r)) = c.C.row(rows[r]);
      const Eigen::Index w = rows[r];
      const std::string tn = "table" + std::to_string((w < 3 * N_ ? w / kCommandPerTable : w - 3 * N_) + 1);
      continuous_.outputs.push_back(
          {tn + "." + std::string(w < 3 * N_ ? kCommandNames[w % kCommandPerTable] : "drive_correction"), ""});
    }
    for (Eigen::Index k = 0; k < c.A.rows(); ++k) continuous_.states.push_back({"chain.x" + std::to_string(k + 1), ""});
  }
  // The discrete realization, as step() runs it.
  input_index_ = used_inputs(d);
  Ad_ = d.A;
  Bd_.resize(d.A.rows(), static_cast<Eigen::Index>(input_index_.size()));
  Dd_.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(input_index_.size()));
  Cd_.resize(static_cast<Eigen::Index>(rows.size()), d.A.rows());
  for (std::size_t k = 0; k < input_index_.size(); ++k) {
    const auto j = static_cast<Eigen::Index>(input_index_[k]);
    Bd_.col(static_cast<Eigen::Index>(k)) = d.B.col(j);
    for (std::size_t r = 0; r < rows.size(); ++r) Dd_(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = d.D(rows[r], j);
  }
  for (std::size_t r = 0; r < rows.size(); ++r) {
    Cd_.row(static_cast<Eigen::Index>(r)) = d.C.row(rows[r]);
    const Eigen::Index w = rows[r];
    output_table_.push_back(static_cast<std::size_t>(w < 3 * N_ ? w / kCommandPerTable : w - 3 * N_));
    output_port_.push_back(w < 3 * N_ ? 1 + static_cast<int>(w % kCommandPerTable) : 0);
  }
}

void CompensatorChain::reset() noexcept {
  for (auto& m : members_) m->reset();
}

void CompensatorChain::step(const LoopSignals& in, std::span<double> drive) noexcept {
  step_with_command(in, acc_cmd_, drive);
}

void CompensatorChain::step_with_command(const LoopSignals& in, std::span<double> command,
                                         std::span<double> drive) noexcept {
  const auto N = static_cast<std::size_t>(N_);
  std::fill(acc_cmd_.begin(), acc_cmd_.end(), 0.0);
  std::fill(acc_drv_.begin(), acc_drv_.end(), 0.0);
  for (std::size_t k = 0; k < members_.size(); ++k) {
    std::copy(in.values.begin(), in.values.end(), signals_.begin());
    if (k > 0) {
      for (int i = 0; i < N_; ++i) {
        double tvc = acc_drv_[static_cast<std::size_t>(i)];
        for (Eigen::Index j = 0; j < K_ref_.cols(); ++j) tvc += K_ref_(i, j) * acc_cmd_[static_cast<std::size_t>(j)];
        signals_[loop_signal_index(i, LoopSignal::kTvcDrive)] += tvc;
        for (int c = 0; c < kCommandPerTable; ++c)
          signals_[loop_signal_index(i, kReferenceSignals[c])] +=
              acc_cmd_[static_cast<std::size_t>(kCommandPerTable * i + c)];
      }
    }
    const LoopSignals mine{in.n_tables, in.t_s, in.dt_s, std::span<const double>(signals_.data(), signals_.size())};
    members_[k]->step_with_command(mine, cmd_, drv_);
    for (std::size_t j = 0; j < cmd_.size(); ++j) acc_cmd_[j] += cmd_[j];
    for (std::size_t i = 0; i < N; ++i) acc_drv_[i] += drv_[i];
  }
  if (command.data() != acc_cmd_.data())
    for (std::size_t j = 0; j < command.size() && j < acc_cmd_.size(); ++j) command[j] = acc_cmd_[j];
  for (std::size_t i = 0; i < drive.size() && i < N; ++i) drive[i] = acc_drv_[i];
  if ((ports_ & kCommandPort) == 0 || command.data() != acc_cmd_.data()) return;
  // step(): no command span to write to, so the commands reach the drive here, as the loop
  // would apply them (K_ref dc).
  for (std::size_t i = 0; i < drive.size() && i < N; ++i)
    for (Eigen::Index j = 0; j < K_ref_.cols(); ++j)
      drive[i] += K_ref_(static_cast<Eigen::Index>(i), j) * acc_cmd_[static_cast<std::size_t>(j)];
}

std::vector<std::string> CompensatorChain::required_signals() const {
  std::vector<std::string> out;
  for (const auto& m : members_)
    for (const std::string& s : m->required_signals())
      if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  return out;
}

DiscreteRealization CompensatorChain::discrete_realization() const noexcept {
  if (!lti_) return {};
  return {&Ad_, &Bd_, &Cd_, &Dd_, input_index_, output_table_, output_port_};
}

std::vector<EstimateTrack> CompensatorChain::estimates() const {
  std::vector<EstimateTrack> out;
  for (const auto& m : members_)
    for (EstimateTrack& e : m->estimates()) out.push_back(std::move(e));
  return out;
}

std::vector<CompensatorEvent> CompensatorChain::events() const {
  std::vector<CompensatorEvent> out;
  for (const auto& m : members_)
    for (CompensatorEvent& e : m->events()) out.push_back(std::move(e));
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  return out;
}

}  // namespace shakearray
