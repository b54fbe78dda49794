#include "shakearray/core/loop.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdio>
#include <stdexcept>
#include <numbers>

#include "shakearray/core/loop_signals.hpp"
#include "shakearray/core/plant.hpp"
#include "shakearray/core/tvc.hpp"

namespace shakearray {

namespace {

// The TVC law plus an LTI compensator as one controller with inputs [r; m] (the layout of
// loop_signals.hpp) and outputs the N drives.
StateSpace controller_with(const LoopSignalLayout& L, const StateSpace& plant, const StateSpace* comp) {
  const int N = L.n_tables;
  const Eigen::Index nr = L.from_reference.cols(), nm = L.from_measurement.cols();
  StateSpace c;
  for (int i = 0; i < N; ++i)
    for (const char* k : {"reference_acceleration", "reference_velocity", "reference_displacement"})
      c.inputs.push_back({"table" + std::to_string(i + 1) + "." + k, ""});
  for (Eigen::Index o : L.measured_outputs) c.inputs.push_back(plant.outputs[static_cast<std::size_t>(o)]);
  for (int i = 0; i < N; ++i) c.outputs.push_back({"table" + std::to_string(i + 1) + ".valve_drive", "1"});
  Eigen::MatrixXd Dtvc(N, nr + nm);
  Dtvc << L.tvc_reference, -L.tvc_feedback;
  if (!comp) {
    c.A.resize(0, 0);
    c.B.resize(0, nr + nm);
    c.C.resize(N, 0);
    c.D = Dtvc;
    return c;
  }
  // Each compensator input as a row over the controller inputs.
  Eigen::MatrixXd S(comp->nu(), nr + nm);
  for (Eigen::Index k = 0; k < comp->nu(); ++k) {
    const std::string& name = comp->inputs[static_cast<std::size_t>(k)].name;
    if (split_table_signal(name).table >= N)
      throw std::invalid_argument("compensator input '" + name + "' names a table the loop does not have");
    const auto idx = static_cast<Eigen::Index>(loop_signal_index(name));
    S.row(k) << L.from_reference.row(idx), L.from_measurement.row(idx);
  }
  // Each output to the drives: a drive correction to its table's, a command correction
  // (the command port) through TVC's reference gains.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(N, comp->ny());
  for (Eigen::Index j = 0; j < comp->ny(); ++j) {
    const std::string& name = comp->outputs[static_cast<std::size_t>(j)].name;
    const auto [t, sig] = split_table_signal(name);
    if (t >= N) throw std::invalid_argument("compensator output '" + name + "' names a table the loop does not have");
    const int port = output_port(sig);
    if (port < 0)
      throw std::invalid_argument("compensator output '" + name +
                                  "' is neither a drive_correction nor a command_acceleration, _velocity or "
                                  "_displacement");
    if (port == 0)
      G(t, j) = 1.0;
    else
      G.col(j) = L.tvc_reference.col(reference_index(t, port - 1));
  }
  c.A = comp->A;
  c.B = comp->B * S;
  c.C = G * comp->C;
  c.D = Dtvc + G * comp->D * S;
  c.states = comp->states;
  for (auto& st : c.states) st.name = "compensator." + st.name;
  return c;
}

}  // namespace

StateSpace feedback_loop(const ModelParams& params, const StateSpace* compensator) {
  params.validate();
  const StateSpace plant = plant_state_space(params);
  const LoopSignalLayout layout = loop_signal_layout(params.n_tables(), params.control_gains(), params.compensator_sensor_errors);
  return close_loop(plant, controller_with(layout, plant, compensator), layout.measured_outputs);
}

ClosedLoop build_closed_loop(const ModelParams& params, const StateSpace* compensator) {
  const int N = params.n_tables();
  ClosedLoop loop;
  loop.n_tables = N;
  loop.integrators_allowed = params.lti && params.lti->command == TableCommand::kAcceleration;
  loop.feedback_loop = feedback_loop(params, compensator);
  loop.system = series(reference_generator(N), loop.feedback_loop);
  if (!loop.feedback_loop.A.allFinite())
    throw UnstableLoopError("the closed loop's matrices are not finite: a parameter is far outside any physical range");
  loop.loop_poles = poles(loop.feedback_loop);
  std::vector<Eigen::Index> acc;
  for (int i = 0; i < N; ++i) acc.push_back(plant_output(i, PlantOutput::kAcceleration));
  loop.acceleration_response = FrequencyEvaluator(select_outputs(loop.feedback_loop, acc));
  return loop;
}

StateSpace valve_return_ratio(const ModelParams& params, const StateSpace* compensator) {
  params.validate();
  const int N = params.n_tables();
  const StateSpace plant = plant_state_space(params);
  const LoopSignalLayout layout = loop_signal_layout(N, params.control_gains(), params.compensator_sensor_errors);
  const StateSpace c = controller_with(layout, plant, compensator);
  // The controller's measurement inputs only (the references are at zero).
  const Eigen::Index nr = layout.from_reference.cols(), nm = layout.from_measurement.cols();
  StateSpace feedback;
  feedback.A = c.A;
  feedback.B = c.B.rightCols(nm);
  feedback.C = c.C;
  feedback.D = c.D.rightCols(nm);
  feedback.states = c.states;
  feedback.inputs.assign(c.inputs.begin() + nr, c.inputs.end());
  for (int i = 0; i < N; ++i) feedback.outputs.push_back({"table" + std::to_string(i + 1) + ".valve_drive_return", "1"});
  return series(select_outputs(plant, layout.measured_outputs), feedback);
}

std::vector<std::complex<double>> ClosedLoop::unstable_poles() const {
  std::vector<std::complex<double>> bad;
  for (const auto& p : loop_poles)
    if (!(p.real() < -1e-9 * std::abs(p)) && !(integrators_allowed && std::abs(p) <= 1e-9))
      bad.push_back(p);  // a NaN pole is never stable
  return bad;
}

Eigen::MatrixXcd ClosedLoop::acceleration_frf(double f_hz) const {
  return acceleration_response.weighted(f_hz, reference_generator_response(n_tables, f_hz));
}

std::string describe_pole(std::complex<double> p) {
  char buf[128];
  const double f = std::abs(p) / (2.0 * std::numbers::pi);
  if (p.imag() == 0.0)
    std::snprintf(buf, sizeof buf, "%+.4g rad/s (%.3g Hz)", p.real(), f);
  else
    std::snprintf(buf, sizeof buf, "%+.4g ± %.4gj rad/s (%.3g Hz)", p.real(), std::abs(p.imag()), f);
  return buf;
}

void require_stable(const ClosedLoop& loop) {
  const auto bad = loop.unstable_poles();
  if (bad.empty()) return;
  std::string rhp, axis;
  int n_rhp = 0, n_axis = 0, n_nan = 0;
  for (const auto& p : bad) {
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag())) {
      ++n_nan;
      continue;
    }
    const bool on_axis = std::abs(p.real()) <= 1e-9 * std::abs(p);
    (on_axis ? n_axis : n_rhp)++;
    if (p.imag() < 0.0) continue;  // a conjugate pair is named once
    std::string& list = on_axis ? axis : rhp;
    list += (list.empty() ? "" : ", ") + describe_pole(on_axis ? std::complex<double>(0.0, p.imag()) : p);
  }
  if (n_nan > 0)
    throw UnstableLoopError("the closed loop's poles are not finite (" + std::to_string(n_nan) +
                            " of them): a parameter is far outside any physical range");
  std::string msg = "unstable closed loop: ";
  if (n_rhp > 0) msg += std::to_string(n_rhp) + " pole(s) in the right half-plane: " + rhp;
  if (n_axis > 0)
    msg += std::string(n_rhp > 0 ? "; " : "") + std::to_string(n_axis) + " pole(s) on the imaginary axis: " + axis;
  throw UnstableLoopError(msg);
}

namespace {
std::vector<Eigen::Index> table_acceleration_rows(int n_tables) {
  std::vector<Eigen::Index> acc;
  for (int i = 0; i < n_tables; ++i) acc.push_back(plant_output(i, PlantOutput::kAcceleration));
  return acc;
}
}  // namespace

LoopResponse::LoopResponse(const StateSpace& feedback_loop, int n_tables, std::span<const double> check_hz,
                           double tol)
    : n_(n_tables) {
  // The loop's 3N reference inputs weighted by the reference generator W0 + W1/s + W2/s^2:
  // one system with the 3 N weighted inputs side by side, recombined per frequency.
  const StateSpace acc = select_outputs(feedback_loop, table_acceleration_rows(n_tables));
  StateSpace sys = acc;
  const auto W = reference_generator_coefficients(n_tables);
  Eigen::MatrixXd B(sys.nx(), 3 * n_tables), D(sys.ny(), 3 * n_tables);
  B << sys.B * W[0], sys.B * W[1], sys.B * W[2];
  D << sys.D * W[0], sys.D * W[1], sys.D * W[2];
  sys.B = B;
  sys.D = D;
  sys.inputs.resize(static_cast<std::size_t>(3 * n_tables));
  ModalEvaluator modal(sys);
  modal_ = modal.agrees(check_hz, tol);
  if (!modal_) {
    exact_ = FrequencyEvaluator(acc);
    poles_ = shakearray::poles(acc);
    return;
  }
  poles_ = modal.poles();
  CV_ = modal.left();
  VB_ = modal.right();
  D_ = std::move(D);
  G_.resize(CV_.cols(), n_tables);
}

Eigen::MatrixXcd LoopResponse::operator()(double f_hz, bool diagonal_only) const {
  const int N = n_;
  if (!modal_) return exact_.weighted(f_hz, reference_generator_response(N, f_hz));
  // H(s) = CV diag(1 / (s - lambda)) (VB0 + VB1 / s + VB2 / s^2), VBk the columns of input
  // group k: the weights combined first, then one product over the modes.
  const Eigen::Index n = CV_.cols();
  const double w = 2.0 * std::numbers::pi * f_hz;
  const std::complex<double> inv_s(0.0, -1.0 / w), inv_s2(-1.0 / (w * w), 0.0);
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::complex<double> lam = poles_(k);
    const double re = -lam.real(), im = w - lam.imag(), d = re * re + im * im;
    const std::complex<double> g(re / d, -im / d);
    for (Eigen::Index j = 0; j < N; ++j)
      G_(k, j) = g * (VB_(k, j) + VB_(k, N + j) * inv_s + VB_(k, 2 * N + j) * inv_s2);
  }
  Eigen::MatrixXcd H = Eigen::MatrixXcd::Zero(N, N);
  for (Eigen::Index i = 0; i < N; ++i)
    for (Eigen::Index j = 0; j < N; ++j) {
      if (diagonal_only && i != j) continue;
      std::complex<double> h = D_(i, j) + D_(i, N + j) * inv_s + D_(i, 2 * N + j) * inv_s2;
      for (Eigen::Index k = 0; k < n; ++k) h += CV_(i, k) * G_(k, j);
      H(i, j) = h;
    }
  return H;
}

std::vector<Eigen::MatrixXcd> loop_frequency_response(const ClosedLoop& loop, std::span<const double> f_hz) {
  std::vector<Eigen::MatrixXcd> H;
  H.reserve(f_hz.size());
  // On a grid of many points, the modal form where it agrees with the exact evaluator to
  // kModalTolerance at kModalChecks points log-spaced over the grid's span.
  std::optional<LoopResponse> modal;
  if (f_hz.size() > kModalMinPoints) {
    const auto [lo, hi] = std::minmax_element(f_hz.begin(), f_hz.end());
    if (*lo > 0.0) {
      const std::vector<double> checks = log_frequencies(*lo, *hi, kModalChecks);
      modal.emplace(loop.feedback_loop, loop.n_tables, checks, kModalTolerance);
      if (!modal->modal()) modal.reset();
    }
  }
  for (double fk : f_hz) {
    H.push_back(modal ? (*modal)(fk) : loop.acceleration_frf(fk));
    if (!H.back().allFinite()) {
      char f[32];
      std::snprintf(f, sizeof f, "%.6g", fk);
      throw std::runtime_error(std::string("freq: the response at f = ") + f +
                               " Hz is not finite (freq.f_min_hz, freq.f_max_hz or a parameter out of range)");
    }
  }
  return H;
}

nlohmann::json poles_json(const Eigen::VectorXcd& p) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& z : p) {
    const double wn = std::abs(z);
    out.push_back({{"re_rad_s", z.real()},
                   {"im_rad_s", z.imag()},
                   {"natural_frequency_hz", wn / (2.0 * std::numbers::pi)},
                   {"damping_ratio", wn > 0.0 ? -z.real() / wn : 1.0}});
  }
  return out;
}

namespace {
nlohmann::json signals_json(const std::vector<Signal>& s) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& x : s) out.push_back({{"name", x.name}, {"unit", x.unit}});
  return out;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json r = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(std::move(r));
  }
  return rows;
}
}  // namespace

nlohmann::json state_space_json(const ClosedLoop& loop) {
  const StateSpace& s = loop.system;
  return {{"description",
           "ShakeArray N-table loop under three-variable control: reference accelerations in, plant outputs out"},
          {"convention", "x' = A x + B u, y = C x + D u; continuous time; SI units (each signal's unit given)"},
          {"A", matrix_json(s.A)},
          {"B", matrix_json(s.B)},
          {"C", matrix_json(s.C)},
          {"D", matrix_json(s.D)},
          {"states", signals_json(s.states)},
          {"inputs", signals_json(s.inputs)},
          {"outputs", signals_json(s.outputs)},
          {"loop_poles", poles_json(loop.loop_poles)},
          {"note",
           "The first 2N states (table{i}.reference_velocity, table{i}.reference_displacement) are the reference "
           "generator's integrators (eigenvalues 0): feed-forward, outside every feedback path. loop_poles are the "
           "eigenvalues of the rest, the closed feedback loop."}};
}

}  // namespace shakearray
