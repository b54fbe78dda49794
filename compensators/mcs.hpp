#pragma once
// Minimal control synthesis ("mcs"), the model-reference adaptive controller of Stoten and
// Gomez, "Adaptive control of shaking tables using the minimal control synthesis
// algorithm", Phil. Trans. R. Soc. A 359 (2001): each table is made to follow a reference
// model of the motion wanted, with gains adapted online from the model's error alone, no
// plant model needed. Here, per table, on top of TVC (the drive port):
//
//   reference model   x_m' = A_m x_m + b_m d_r,  x_m = [displacement, velocity],
//                     A_m = [0 1; -w_m^2 -2 zeta_m w_m], b_m = [0; w_m^2]  (unit DC gain)
//   plant state       x_p = [measured displacement, measured velocity]
//   error             x_e = x_m - x_p,  y_e = C_e x_e = w_e e_d + e_v   (C_e = [w_e 1])
//   gains             K(t)   = alpha int y_e x_p^T dt + beta y_e x_p^T
//                     K_R(t) = alpha int y_e d_r dt   + beta y_e d_r
//   correction        u = K(t) x_p + K_R(t) d_r
//
// the algorithm's integral-plus-proportional adaptation, beta = beta_ratio alpha. The model
// is integrated exactly (zero-order hold) at the controller rate; the integrals by the
// rectangle rule. The gains are in drive per metre and per m/s: alpha's scale is the
// drive's (a valve fraction) over the motion's. The reference model's bandwidth sets what
// the table is asked to do: far above the loop's, and the adaptation asks for a drive it
// cannot give. It needs no model of the table (it runs on any plant) and is adaptive.

#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct McsParams {
  double model_frequency_hz = 20.0;  // w_m / 2 pi
  double model_damping_ratio = 1.0;  // zeta_m
  double error_weight_per_s = 60.0;  // w_e in y_e = w_e e_d + e_v
  double alpha = 200.0;              // integral adaptive gain [1 / (m^2 s)] (drive per m per m of error per s)
  double beta_ratio = 0.1;           // beta / alpha [s]
  [[nodiscard]] static const ParamTable<McsParams>& table();
  void validate(double sample_rate_hz) const;
};

class MinimalControlSynthesis final : public Compensator {
 public:
  MinimalControlSynthesis(int n_tables, const McsParams& p, double sample_rate_hz);
  [[nodiscard]] std::string_view name() const noexcept override { return "mcs"; }
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override {
    return {"reference_displacement", "measured_displacement", "measured_velocity"};
  }

 private:
  McsParams p_;
  int N_ = 0;
  double T_ = 0.0, beta_ = 0.0;
  double phi_[2][2] = {}, gamma_[2] = {};
  struct Table {
    double xm[2] = {0.0, 0.0};     // the reference model's state
    double ki[3] = {0.0, 0.0, 0.0};  // the integral gains: on x_p (2), on d_r
  };
  std::vector<Table> t_;
};

void register_mcs(CompensatorRegistry& r);

}  // namespace shakearray
