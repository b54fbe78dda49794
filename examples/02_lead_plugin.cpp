// 02: a compensator of your own as a plugin, built out of the project against the installed
// package and used by every subcommand: `shakearray simulate --plugin example_02_lead_plugin.so
// --set compensator.name=lead` (and freq, bench, tune, iterate; docs/plugins.md).
//
// The compensator: a phase lead on TVC's drive. Each table's drive becomes L(s) u_tvc with
//   L(s) = (s / w_z + 1) / (s / w_p + 1)   (unit DC gain, w_p / w_z at high frequency),
// so its correction is c = (L - 1) u_tvc, an LTI compensator given by its continuous state
// space (so that freq and the suite's frequency columns take it exactly).
#include <numbers>

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/plugin.hpp"

namespace {

struct LeadParams {
  double zero_hz = 30.0;
  double pole_hz = 45.0;
  static const shakearray::ParamTable<LeadParams>& table() {
    static const shakearray::ParamTable<LeadParams> t{
        shakearray::number("zero_hz", &LeadParams::zero_hz, "Hz", shakearray::Range::above(0.0), "the lead's zero"),
        shakearray::number("pole_hz", &LeadParams::pole_hz, "Hz", shakearray::Range::above(0.0),
                           "the lead's pole (above the zero: a lead)")};
    return t;
  }
};

shakearray::StateSpace lead_realization(int n_tables, const LeadParams& p) {
  // L - 1 = (s/wz - s/wp) / (s/wp + 1) = (wp/wz - 1) s / (s + wp): one state per table,
  // x' = -wp x + u, c = -(wp/wz - 1) wp x + (wp/wz - 1) u.
  const double wz = 2 * std::numbers::pi * p.zero_hz, wp = 2 * std::numbers::pi * p.pole_hz, k = wp / wz - 1.0;
  shakearray::StateSpace s;
  const auto N = static_cast<Eigen::Index>(n_tables);
  s.A = -wp * Eigen::MatrixXd::Identity(N, N);
  s.B = Eigen::MatrixXd::Identity(N, N);
  s.C = -k * wp * Eigen::MatrixXd::Identity(N, N);
  s.D = k * Eigen::MatrixXd::Identity(N, N);
  for (int i = 0; i < n_tables; ++i) {
    const std::string tn = "table" + std::to_string(i + 1);
    s.states.push_back({tn + ".lead.x", "1"});
    s.inputs.push_back({tn + ".tvc_drive", "1"});
    s.outputs.push_back({tn + ".drive_correction", "1"});
  }
  return s;
}

class Lead final : public shakearray::LtiCompensator {
 public:
  Lead(int n_tables, const LeadParams& p, double fs) : LtiCompensator(lead_realization(n_tables, p), fs) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "lead"; }
};

}  // namespace

SHAKEARRAY_PLUGIN_COMPENSATORS(registry) {
  registry.add(shakearray::compensator_entry<LeadParams>(
      "lead", "a phase lead on TVC's drive (example 02, a plugin)", LeadParams::table(),
      [](const LeadParams& p, const shakearray::CompensatorContext& ctx) {
        if (!(p.pole_hz > p.zero_hz)) throw std::invalid_argument("compensator.pole_hz must be above zero_hz (a lead)");
        return std::make_unique<Lead>(ctx.model->n_tables(), p, ctx.sample_rate_hz);
      }));
}
