#include "shakearray/core/loop_signals.hpp"

#include "shakearray/core/tvc.hpp"

namespace shakearray {

namespace {
PlantOutput plant_output_of(LoopSignal s) {
  switch (s) {
    case LoopSignal::kMeasuredDisplacement:
      return PlantOutput::kMeasuredDisplacement;
    case LoopSignal::kMeasuredVelocity:
      return PlantOutput::kMeasuredVelocity;
    case LoopSignal::kMeasuredAcceleration:
      return PlantOutput::kMeasuredAcceleration;
    case LoopSignal::kMeasuredDeltaP:
      return PlantOutput::kMeasuredDeltaP;
    default:
      return PlantOutput::kMeasuredForce;
  }
}
}  // namespace

Eigen::MatrixXd LoopSignalLayout::measurement_matrix(const StateSpace& plant) const {
  Eigen::MatrixXd C(static_cast<Eigen::Index>(measured_outputs.size()), plant.nx());
  for (std::size_t k = 0; k < measured_outputs.size(); ++k)
    C.row(static_cast<Eigen::Index>(k)) = plant.C.row(measured_outputs[k]);
  return C;
}

LoopSignalLayout loop_signal_layout(int N, const TvcGains& gains, const CompensatorSensorErrors& errors) {
  LoopSignalLayout L;
  L.n_tables = N;
  const Eigen::Index nr = kReferencesPerTable * N, nm = kMeasurementsPerTable * N, ns = kLoopSignalsPerTable * N;
  for (int i = 0; i < N; ++i)
    for (LoopSignal s : kMeasuredSignals) L.measured_outputs.push_back(plant_output(i, plant_output_of(s)));
  // The TVC law of tvc.hpp, inputs [3N references; (x_m, v_m, a_m) per table], spread
  // onto m.
  const StateSpace tvc = tvc_feedback(N, gains);
  L.tvc_reference = tvc.D.leftCols(nr);
  L.tvc_feedback = Eigen::MatrixXd::Zero(N, nm);
  const LoopSignal tvc_measured[3] = {LoopSignal::kMeasuredDisplacement, LoopSignal::kMeasuredVelocity,
                                      LoopSignal::kMeasuredAcceleration};
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < 3; ++k) L.tvc_feedback.col(measurement_index(i, tvc_measured[k])) = -tvc.D.col(nr + 3 * i + k);
  L.from_reference = Eigen::MatrixXd::Zero(ns, nr);
  L.from_measurement = Eigen::MatrixXd::Zero(ns, nm);
  auto row = [](int i, LoopSignal s) { return static_cast<Eigen::Index>(loop_signal_index(i, s)); };
  for (int i = 0; i < N; ++i) {
    L.from_reference(row(i, LoopSignal::kReferenceAcceleration), reference_index(i, 0)) = 1.0;
    L.from_reference(row(i, LoopSignal::kReferenceVelocity), reference_index(i, 1)) = 1.0;
    L.from_reference(row(i, LoopSignal::kReferenceDisplacement), reference_index(i, 2)) = 1.0;
    for (LoopSignal s : kMeasuredSignals) {
      const double error = s == LoopSignal::kMeasuredAcceleration                                ? errors.acceleration
                           : s == LoopSignal::kMeasuredDeltaP || s == LoopSignal::kMeasuredForce ? errors.force
                                                                                                  : 0.0;
      L.from_measurement(row(i, s), measurement_index(i, s)) = 1.0 - error;
    }
    L.from_reference.row(row(i, LoopSignal::kTvcDrive)) = L.tvc_reference.row(i);
    L.from_measurement.row(row(i, LoopSignal::kTvcDrive)) = -L.tvc_feedback.row(i);
  }
  return L;
}

}  // namespace shakearray
