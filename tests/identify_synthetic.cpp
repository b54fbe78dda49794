#include "identify_synthetic.hpp"

#include <cmath>
#include <numeric>
#include <random>

#include "shakearray/core/plant.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray::testing {

identify::LabRecord synthetic_table_record(const Config& config, const SyntheticTable& s) {
  Config c = config.without_specimen();
  c.set("array.tables=1");
  const ModelParams params = c.model();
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
  identify::LabRecord r;
  r.file = "synthetic";
  r.format = "synthetic";
  r.fs_hz = fs;
  r.samples = drive.size();
  auto add = [&](const char* name, identify::Role role, std::vector<double> v) {
    identify::LabChannel ch;
    ch.name = name;
    ch.column = name;
    ch.role = role;
    ch.unit = identify::si_unit(identify::quantity_of(role));
    ch.si = std::move(v);
    r.channels.push_back(std::move(ch));
  };
  add("drive", identify::Role::kDrive, drive);
  add("displacement", identify::Role::kDisplacement, y[0]);
  add("acceleration", identify::Role::kAcceleration, y[1]);
  add("delta_p", identify::Role::kDeltaP, y[2]);
  return r;
}

}  // namespace shakearray::testing
