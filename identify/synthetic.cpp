#include "shakearray/identify/synthetic.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <numeric>
#include <random>

#include "shakearray/core/fft.hpp"
#include "shakearray/core/plant.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray::identify {

namespace {
Config bare_single_table(const Config& config) {
  Config c = config.without_specimen();
  c.set("array.tables=1");
  return c;
}
}  // namespace

TableParams synthetic_table_truth(const Config& config) { return bare_single_table(config).model().tables.at(0); }

TableParams perturbed_table(const TableParams& truth, bool sensor) {
  TableParams t = truth;
  t.mass_kg *= 1.2;
  t.bulk_modulus_pa *= 0.8;
  t.flow_pressure_coefficient_m5_per_n_s *= 1.3;
  t.flow_gain_m3_per_s *= 0.9;
  t.valve.natural_frequency_hz *= 1.1;
  t.valve.damping_ratio *= 0.85;
  if (sensor) {
    t.sensor.natural_frequency_hz *= 1.1;
    t.sensor.damping_ratio *= 0.9;
  }
  return t;
}

LabRecord synthetic_table_record(const Config& config, const SyntheticTable& s) {
  const ModelParams params = bare_single_table(config).model();
  const StateSpace plant = plant_state_space(params);
  const DiscreteSystem d = discretize_zoh(plant, 1.0 / s.fs_hz);
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * s.fs_hz));
  std::vector<double> u = band_limited_noise(n, s.fs_hz, s.band_lo_hz, s.band_hi_hz, s.seed);
  // Rest at both ends: a half-second cosine ramp.
  const auto ramp = static_cast<std::size_t>(0.5 * s.fs_hz);
  for (std::size_t k = 0; k < ramp && k < n; ++k) {
    const double w = 0.5 - 0.5 * std::cos(M_PI * static_cast<double>(k) / static_cast<double>(ramp));
    u[k] *= w;
    u[n - 1 - k] *= w;
  }
  for (double& v : u) v *= s.drive_rms;
  const PlantOutput outs[] = {PlantOutput::kMeasuredDisplacement, PlantOutput::kMeasuredAcceleration,
                              PlantOutput::kMeasuredDeltaP};
  std::vector<std::vector<double>> y(3, std::vector<double>(n));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(plant.nx());
  for (std::size_t k = 0; k < n; ++k) {
    for (int j = 0; j < 3; ++j) y[static_cast<std::size_t>(j)][k] = plant.C.row(plant_output(0, outs[j])).dot(x);
    x = d.Phi * x + d.Gamma.col(0) * u[k];
  }
  std::vector<double> drive = u;
  double fs = s.fs_hz;
  if (s.record_fs_hz > 0.0) {
    drive = resample(drive, s.fs_hz, s.record_fs_hz);
    for (auto& ch : y) ch = resample(ch, s.fs_hz, s.record_fs_hz);
    fs = s.record_fs_hz;
  }
  std::mt19937_64 rng(s.seed + 1);
  std::normal_distribution<double> g(0.0, 1.0);
  const double noise = std::pow(10.0, -s.snr_db / 20.0);
  for (auto& ch : y) {
    const double rms = std::sqrt(std::inner_product(ch.begin(), ch.end(), ch.begin(), 0.0) / static_cast<double>(ch.size()));
    for (double& v : ch) v += noise * rms * g(rng);
  }
  LabRecord r;
  r.file = "synthetic";
  r.format = "synthetic";
  r.fs_hz = fs;
  r.samples = drive.size();
  auto add = [&](const char* name, Role role, std::vector<double> v) {
    LabChannel ch;
    ch.name = name;
    ch.column = name;
    ch.role = role;
    ch.quantity = quantity_of(role);
    ch.unit = si_unit(ch.quantity);
    ch.si = std::move(v);
    r.channels.push_back(std::move(ch));
  };
  add("drive", Role::kDrive, drive);
  add("displacement", Role::kDisplacement, y[0]);
  add("acceleration", Role::kAcceleration, y[1]);
  add("delta_p", Role::kDeltaP, y[2]);
  return r;
}


LabRecord synthetic_specimen_record(const SyntheticSpecimen& s, SpecimenTruth* truth) {
  if (s.storeys < 1 || s.storeys > 3) throw std::invalid_argument("synthetic_specimen_record: storeys must be 1 to 3");
  const int ns = s.storeys;
  const auto N = static_cast<Eigen::Index>(ns);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(N, N), K = Eigen::MatrixXd::Zero(N, N);
  for (int i = 0; i < ns; ++i) M(i, i) = s.masses_kg[i];
  for (int i = 0; i < ns; ++i) {  // storey i joins floor i-1 (the base for i = 0) and floor i
    K(i, i) += s.stiffness_n_per_m[i];
    if (i > 0) {
      K(i - 1, i - 1) += s.stiffness_n_per_m[i];
      K(i - 1, i) -= s.stiffness_n_per_m[i];
      K(i, i - 1) -= s.stiffness_n_per_m[i];
    }
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(K, M);  // Phi^T M Phi = I
  const Eigen::VectorXd w = eig.eigenvalues().cwiseSqrt();
  const Eigen::MatrixXd Phi = eig.eigenvectors();
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(N, N);
  for (int i = 0; i < ns; ++i) Z(i, i) = 2.0 * s.damping[i] * w(i);
  const Eigen::MatrixXd C = M * Phi * Z * Phi.transpose() * M;
  truth->frequency_hz.clear();
  truth->damping_ratio.clear();
  for (int i = 0; i < ns; ++i) {
    truth->frequency_hz.push_back(w(i) / (2.0 * M_PI));
    truth->damping_ratio.push_back(s.damping[i]);
  }
  // States z, z'; input a_b; outputs z'' + a_b.
  const Eigen::MatrixXd Minv = M.inverse();
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  sys.A.topRightCorner(N, N) = Eigen::MatrixXd::Identity(N, N);
  sys.A.bottomLeftCorner(N, N) = -Minv * K;
  sys.A.bottomRightCorner(N, N) = -Minv * C;
  sys.B = Eigen::MatrixXd::Zero(2 * N, 1);
  sys.B.bottomRows(N) = -Eigen::VectorXd::Ones(N);
  sys.C = sys.A.bottomRows(N);
  sys.D = Eigen::MatrixXd::Zero(N, 1);  // z'' + a_b = -M^-1 (K z + C z'): the base's own cancels
  sys.states.assign(static_cast<std::size_t>(2 * ns), {"z", "m"});
  sys.inputs = {{"base_acceleration", "m/s^2"}};
  sys.outputs.assign(static_cast<std::size_t>(ns), {"floor_acceleration", "m/s^2"});
  const DiscreteSystem d = discretize_zoh(sys, 1.0 / s.fs_hz);
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * s.fs_hz));
  std::vector<double> ab = band_limited_noise(n, s.fs_hz, s.band_lo_hz, s.band_hi_hz, s.seed);
  std::vector<std::vector<double>> y(static_cast<std::size_t>(ns), std::vector<double>(n));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * N);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::VectorXd out = sys.C * x;
    for (int j = 0; j < ns; ++j) y[static_cast<std::size_t>(j)][k] = out(j);
    x = d.Phi * x + d.Gamma.col(0) * ab[k];
  }
  std::mt19937_64 rng(s.seed + 1);
  std::normal_distribution<double> g(0.0, 1.0);
  const double noise = std::pow(10.0, -s.snr_db / 20.0);
  LabRecord r;
  r.file = "synthetic specimen";
  r.format = "synthetic";
  r.fs_hz = s.fs_hz;
  r.samples = n;
  auto add = [&](std::string name, std::vector<double> v) {
    const double rms = std::sqrt(std::inner_product(v.begin(), v.end(), v.begin(), 0.0) / static_cast<double>(v.size()));
    for (double& e : v) e += noise * rms * g(rng);
    LabChannel ch;
    ch.name = name;
    ch.column = name;
    ch.role = Role::kAcceleration;
    ch.unit = "m/s^2";
    ch.si = std::move(v);
    r.channels.push_back(std::move(ch));
  };
  add("base", ab);
  for (int j = 0; j < ns; ++j) add("floor" + std::to_string(j + 1), y[static_cast<std::size_t>(j)]);
  return r;
}


LabRecord synthetic_transfer_record(const SyntheticTransfer& s) {
  // A chain: the pair's two states (if any), then one state per real pole, each stage
  // driven by the one before; the gain on the first.
  const int pair_states = s.pole_pair ? 2 : 0;
  const auto ns = static_cast<Eigen::Index>(pair_states + static_cast<int>(s.real_poles_hz.size()));
  if (ns == 0) throw std::invalid_argument("synthetic_transfer_record: no pole");
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Zero(ns, ns);
  sys.B = Eigen::MatrixXd::Zero(ns, 1);
  sys.C = Eigen::MatrixXd::Zero(1, ns);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  Eigen::Index out = -1;  // the state that is the chain's output so far (-1: the input)
  double in_gain = s.gain;
  if (s.pole_pair) {
    const double w = 2.0 * M_PI * s.frequency_hz;
    sys.A(0, 1) = 1.0;
    sys.A(1, 0) = -w * w;
    sys.A(1, 1) = -2.0 * s.damping_ratio * w;
    sys.B(1, 0) = in_gain * w * w;
    in_gain = 1.0;
    out = 0;
  }
  for (std::size_t i = 0; i < s.real_poles_hz.size(); ++i) {
    const double w = 2.0 * M_PI * s.real_poles_hz[i];
    const Eigen::Index k = pair_states + static_cast<Eigen::Index>(i);
    sys.A(k, k) = -w;
    if (out < 0)
      sys.B(k, 0) = in_gain * w;
    else
      sys.A(k, out) = w;
    in_gain = 1.0;
    out = k;
  }
  sys.C(0, out) = 1.0;
  sys.states.assign(static_cast<std::size_t>(ns), {"x", "1"});
  sys.inputs = {{"command", "1"}};
  sys.outputs = {{"response", "1"}};
  const DiscreteSystem d = discretize_zoh(sys, 1.0 / s.fs_hz);
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * s.fs_hz));
  const std::vector<double> u = band_limited_noise(n, s.fs_hz, s.band_lo_hz, s.band_hi_hz, s.seed);
  std::vector<double> y(n, 0.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(ns);
  for (std::size_t k = 0; k < n; ++k) {
    if (k >= static_cast<std::size_t>(s.delay_samples)) y[k] = sys.C.row(0).dot(x);
    if (k >= static_cast<std::size_t>(s.delay_samples)) x = d.Phi * x + d.Gamma * u[k - static_cast<std::size_t>(s.delay_samples)];
  }
  std::mt19937_64 rng(s.seed + 1);
  std::normal_distribution<double> g(0.0, 1.0);
  const double rms = std::sqrt(std::inner_product(y.begin(), y.end(), y.begin(), 0.0) / static_cast<double>(n));
  for (double& v : y) v += std::pow(10.0, -s.snr_db / 20.0) * rms * g(rng);
  LabRecord r;
  r.file = "synthetic transfer";
  r.format = "synthetic";
  r.fs_hz = s.fs_hz;
  r.samples = n;
  r.channels.push_back({"command", "command", Role::kReference, "m/s^2", u});
  r.channels.push_back({"response", "response", Role::kAcceleration, "m/s^2", y});
  return r;
}

LabRecord synthetic_closed_loop_record(const SyntheticClosedLoop& s) {
  const double w = 2.0 * M_PI * s.frequency_hz;
  StateSpace sys;
  sys.A = Eigen::MatrixXd(2, 2);
  sys.A << 0.0, 1.0, -w * w, -2.0 * s.damping_ratio * w;
  sys.B = Eigen::MatrixXd(2, 1);
  sys.B << 0.0, s.gain * w * w;
  sys.C = Eigen::MatrixXd(1, 2);
  sys.C << 1.0, 0.0;
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  sys.states.assign(2, {"x", "1"});
  sys.inputs = {{"drive", "1"}};
  sys.outputs = {{"displacement", "m"}};
  const DiscreteSystem d = discretize_zoh(sys, 1.0 / s.fs_hz);
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * s.fs_hz));
  std::vector<double> r = band_limited_noise(n, s.fs_hz, s.band_lo_hz, s.band_hi_hz, s.seed);
  for (double& v : r) v *= 1e-3;  // 1 mm RMS
  std::mt19937_64 rng(s.seed + 1);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto delay = static_cast<std::size_t>(std::max(0, s.delay_samples));
  std::vector<double> u(n, 0.0), ym(n, 0.0);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  const double a = std::exp(-2.0 * M_PI * s.noise_corner_hz / s.fs_hz), sigma = s.noise_rms * 1e-3;
  double noise = sigma * g(rng);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) noise = a * noise + std::sqrt(1.0 - a * a) * sigma * g(rng);  // stationary, RMS sigma
    ym[k] = sys.C.row(0).dot(x) + noise;
    u[k] = s.kp * (r[k] - ym[k]) + s.kff * r[k];
    const double u_in = k >= delay ? u[k - delay] : 0.0;
    x = d.Phi * x + d.Gamma * u_in;
  }
  LabRecord rec;
  rec.file = "synthetic closed loop";
  rec.format = "synthetic";
  rec.fs_hz = s.fs_hz;
  rec.samples = n;
  auto add = [&](const char* name, Role role, const char* unit, std::vector<double> v, Quantity q) {
    LabChannel ch;
    ch.name = name;
    ch.column = name;
    ch.role = role;
    ch.unit = unit;
    ch.si = std::move(v);
    ch.quantity = q;
    rec.channels.push_back(std::move(ch));
  };
  add("r", Role::kReference, "m", r, Quantity::kLength);
  add("u", Role::kDrive, "1", u, Quantity::kDrive);
  add("y", Role::kDisplacement, "m", ym, Quantity::kLength);
  return rec;
}

std::vector<std::string> SyntheticLab::truth_sets() {
  return {"array.tables=1",
          "table.model=transfer",
          "table.delay_s=0.0065",
          "table.transfer.gain=1.0",
          "table.transfer.pole_pairs=[[14.0, 0.6]]",
          "table.transfer.real_poles_hz=[45.0]",
          "specimen.model=modal",
          "specimen.attached_to=[\"table1\"]",
          "specimen.total_mass_kg=3000.0",
          "specimen.modal_frequencies_hz=[3.1, 9.4]",
          "specimen.modal_damping_ratios=[0.03, 0.02]",
          "specimen.modal_mass_fractions=[0.9, 0.1]",
          "specimen.outputs=[\"floor1\", \"floor2\"]",
          "specimen.modal_residues=[[0.55, 0.45], [1.25, -0.25]]"};
}

LabRecord synthetic_lab_record(const SyntheticLab& s) {
  Config truth;
  for (const std::string& a : SyntheticLab::truth_sets()) truth.set(a);
  truth.set_value("simulate.sample_rate_hz", s.fs_hz);
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * s.fs_hz));
  // A displacement whose spectrum is flat to 8 Hz and falls as 1/f^2 above it (so its
  // acceleration rises as f^2 to 8 Hz and is flat above): band-limited noise divided by
  // w^2 + w_c^2 in the frequency domain, both the table's band and the specimen's excited.
  const std::vector<double> acc = band_limited_noise(n, s.fs_hz, s.band_lo_hz, s.band_hi_hz, s.seed);
  Fft fft;
  std::vector<std::complex<double>> A;
  fft.forward_real(acc, A);
  for (std::size_t k = 0; k < A.size(); ++k) {
    const double f = static_cast<double>(k) * s.fs_hz / static_cast<double>(n);
    const double w = 2.0 * M_PI * f, wc = 2.0 * M_PI * 8.0;
    A[k] = f > 0.0 ? A[k] / (w * w + wc * wc) : 0.0;
  }
  std::vector<double> d;
  fft.inverse_real(A, n, d);
  const double rms = std::sqrt(std::inner_product(d.begin(), d.end(), d.begin(), 0.0) / static_cast<double>(n));
  for (double& v : d) v *= s.reference_rms_m / rms;
  // The table starts and ends at rest: 1 s cosine ramps.
  const auto ramp = static_cast<std::size_t>(s.fs_hz);
  for (std::size_t k = 0; k < ramp && 2 * k < n; ++k) {
    const double w = 0.5 * (1.0 - std::cos(M_PI * static_cast<double>(k) / static_cast<double>(ramp)));
    d[k] *= w;
    d[n - 1 - k] *= w;
  }
  Reference ref;
  ref.fs_hz = s.fs_hz;
  ref.displacement_m = d;
  ref.velocity_m_s.assign(n, 0.0);
  ref.acceleration_m_s2.assign(n, 0.0);
  const double T = 1.0 / s.fs_hz;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    ref.velocity_m_s[k] = (d[k + 1] - d[k - 1]) / (2.0 * T);
    ref.acceleration_m_s2[k] = (d[k + 1] - 2.0 * d[k] + d[k - 1]) / (T * T);
  }
  SimulationOptions o = truth.simulation_options();
  Simulator sim(truth.model(), o);
  TimeHistory log;
  const Reference refs[1] = {ref};
  if (sim.run(refs, &log).status != RunStatus::kOk) throw std::logic_error("synthetic_lab_record: the truth's run failed");
  std::mt19937_64 rng(s.seed + 1);
  std::normal_distribution<double> g(0.0, 1.0);
  const double noise = std::pow(10.0, -s.snr_db / 20.0);
  LabRecord r;
  r.file = "synthetic lab";
  r.format = "synthetic";
  r.fs_hz = s.fs_hz;
  r.samples = n;
  auto add = [&](const std::string& name, Role role, Quantity q, std::vector<double> v, bool noisy) {
    const double vr = std::sqrt(std::inner_product(v.begin(), v.end(), v.begin(), 0.0) / static_cast<double>(v.size()));
    if (noisy)
      for (double& e : v) e += noise * vr * g(rng);
    LabChannel ch;
    ch.name = name;
    ch.column = name;
    ch.role = role;
    ch.quantity = q;
    ch.unit = si_unit(q);
    ch.si = std::move(v);
    r.channels.push_back(std::move(ch));
  };
  add("xref", Role::kReference, Quantity::kLength, d, false);  // a digital command: exact
  add("x", Role::kDisplacement, Quantity::kLength, log.channel("table1.displacement_m"), true);
  add("a", Role::kAcceleration, Quantity::kAcceleration, log.channel("table1.acceleration_m_s2"), true);
  add("floor1", Role::kAcceleration, Quantity::kAcceleration, log.channel("specimen.floor1.acceleration_m_s2"), true);
  add("floor2", Role::kAcceleration, Quantity::kAcceleration, log.channel("specimen.floor2.acceleration_m_s2"), true);
  return r;
}

void write_lab_csv(const std::filesystem::path& path, const LabRecord& r) {
  std::ofstream o(path);
  o << "time";
  for (const auto& c : r.channels) o << "," << c.name;
  o << "\n";
  char buf[40];
  for (std::size_t k = 0; k < r.samples; ++k) {
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(k) / r.fs_hz);
    o << buf;
    for (const auto& c : r.channels) {
      std::snprintf(buf, sizeof buf, ",%.12g", c.si[k]);
      o << buf;
    }
    o << "\n";
  }
  if (!o.flush()) throw std::runtime_error("cannot write the lab record '" + path.string() + "'");
}

}  // namespace shakearray::identify
