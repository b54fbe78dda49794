#include "shakearray/core/specimen.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {
std::string dims(const Eigen::MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

void check_symmetric_psd(const Eigen::MatrixXd& m, const std::string& key) {
  if (m.size() == 0) return;
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if (!m.allFinite()) throw std::invalid_argument(key + " has a non-finite entry");
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale)
    throw std::invalid_argument(key + " must be symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m, Eigen::EigenvaluesOnly);
  const double lo = eig.eigenvalues().minCoeff();
  if (lo < -1e-9 * scale)
    throw std::invalid_argument(key + " must be positive semi-definite (smallest eigenvalue " +
                                check::format_value(lo) + ")");
}
}  // namespace

void Specimen::validate(int n_tables) const {
  const Eigen::Index n = interior_dofs();
  const Eigen::Index nt = n + boundary_dofs();
  if (attachment_names.size() != attachment_tables.size())
    throw std::invalid_argument("specimen.attachments: " + std::to_string(attachment_names.size()) + " names for " +
                                std::to_string(attachment_tables.size()) + " attachment points");
  for (std::size_t b = 0; b < attachment_tables.size(); ++b) {
    const int t = attachment_tables[b];
    if (t < 0 || t >= n_tables)
      throw std::invalid_argument("specimen attachment '" + attachment_names[b] + "' refers to table" +
                                  std::to_string(t + 1) + ", but array.tables = " + std::to_string(n_tables));
  }
  if (mass_kg.rows() != n || mass_kg.cols() != n)
    throw std::invalid_argument("specimen.mass_matrix_kg is " + dims(mass_kg) + ", expected " + std::to_string(n) +
                                "x" + std::to_string(n) + " (one row per interior DOF)");
  if (stiffness_n_per_m.rows() != nt || stiffness_n_per_m.cols() != nt)
    throw std::invalid_argument("specimen.stiffness_matrix_n_per_m is " + dims(stiffness_n_per_m) + ", expected " +
                                std::to_string(nt) + "x" + std::to_string(nt) + " (interior then attachment DOFs)");
  if (damping_n_s_per_m.rows() != nt || damping_n_s_per_m.cols() != nt)
    throw std::invalid_argument("specimen.damping_matrix_n_s_per_m is " + dims(damping_n_s_per_m) + ", expected " +
                                std::to_string(nt) + "x" + std::to_string(nt) + " (interior then attachment DOFs)");
  check_symmetric_psd(stiffness_n_per_m, "specimen.stiffness_matrix_n_per_m");
  check_symmetric_psd(damping_n_s_per_m, "specimen.damping_matrix_n_s_per_m");
  check_symmetric_psd(mass_kg, "specimen.mass_matrix_kg");
  if (!boundary_mass_kg.empty() && boundary_mass_kg.size() != attachment_tables.size())
    throw std::invalid_argument("specimen: " + std::to_string(boundary_mass_kg.size()) + " boundary masses for " +
                                std::to_string(attachment_tables.size()) + " attachment points");
  for (double m : boundary_mass_kg)
    if (!(m >= 0.0) || !std::isfinite(m))
      throw std::invalid_argument("specimen: a boundary mass of " + check::format_value(m) + " kg must be >= 0");
  if (output_names.size() != static_cast<std::size_t>(output_matrix.rows()) ||
      (output_matrix.rows() > 0 && output_matrix.cols() != nt))
    throw std::invalid_argument("specimen: " + std::to_string(output_names.size()) + " output names for an output matrix of " +
                                dims(output_matrix) + " (expected one row per output, " + std::to_string(nt) +
                                " columns)");
  if (!output_matrix.allFinite()) throw std::invalid_argument("specimen.modal_residues has a non-finite entry");
  if (n > 0) {
    Eigen::LLT<Eigen::MatrixXd> llt(mass_kg);
    if (llt.info() != Eigen::Success)
      throw std::invalid_argument("specimen.mass_matrix_kg must be positive definite (every interior DOF needs mass)");
  }
}

double LumpedSpecimen::stiffness_n_per_m() const noexcept {
  const double w = 2.0 * std::numbers::pi * natural_frequency_hz;
  return mass_kg * w * w / static_cast<double>(tables.size());
}

double LumpedSpecimen::damping_n_s_per_m() const noexcept {
  return 2.0 * damping_ratio * std::sqrt(stiffness_n_per_m() * mass_kg / static_cast<double>(tables.size()));
}

const ParamTable<LumpedSpecimen>& LumpedSpecimen::table() {
  using P = LumpedSpecimen;
  static const ParamTable<P> t{
      number("mass_kg", &P::mass_kg, "kg", Range::plausible(0.0, 1e12), "M_p"),
      number("natural_frequency_hz", &P::natural_frequency_hz, "Hz", Range::plausible(0.0, 1e5),
             "f_p, the specimen mode with the tables held still"),
      number("damping_ratio", &P::damping_ratio, "1", Range::half_open(0.0, 1.0), "zeta_p of that mode"),
  };
  return t;
}

void LumpedSpecimen::validate(int n_tables) const {
  check_params(table(), *this, "specimen");
  if (tables.empty()) throw std::invalid_argument("specimen.attached_to must list at least one table");
  for (std::size_t i = 0; i < tables.size(); ++i) {
    if (tables[i] < 0 || tables[i] >= n_tables)
      throw std::invalid_argument("specimen.attached_to: table" + std::to_string(tables[i] + 1) +
                                  " does not exist (array.tables = " + std::to_string(n_tables) + ")");
    for (std::size_t j = 0; j < i; ++j)
      if (tables[j] == tables[i])
        throw std::invalid_argument("specimen.attached_to lists table" + std::to_string(tables[i] + 1) + " twice");
  }
}

Specimen LumpedSpecimen::to_specimen() const {
  const auto na = static_cast<Eigen::Index>(tables.size());
  Specimen s;
  s.dof_names = {"specimen"};
  for (int t : tables) {
    s.attachment_tables.push_back(t);
    s.attachment_names.push_back("table" + std::to_string(t + 1));
  }
  s.mass_kg = Eigen::MatrixXd::Constant(1, 1, mass_kg);
  // One spring between the mass (DOF 0) and each boundary DOF b: the element matrix
  // k [[1, -1], [-1, 1]] assembled for every attachment.
  Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(na + 1, na + 1);
  for (Eigen::Index b = 1; b <= na; ++b) {
    unit(0, 0) += 1.0;
    unit(b, b) += 1.0;
    unit(0, b) -= 1.0;
    unit(b, 0) -= 1.0;
  }
  s.stiffness_n_per_m = stiffness_n_per_m() * unit;
  s.damping_n_s_per_m = damping_n_s_per_m() * unit;
  return s;
}

void ModalSpecimen::validate(int n_tables) const {
  const std::size_t M = frequency_hz.size();
  if (M == 0) throw std::invalid_argument("specimen.modal_frequencies_hz must list at least one mode");
  if (damping_ratio.size() != M)
    throw std::invalid_argument("specimen.modal_damping_ratios has " + std::to_string(damping_ratio.size()) +
                                " entries for " + std::to_string(M) + " modes");
  if (effective_mass_kg.size() != M)
    throw std::invalid_argument("specimen.modal_masses_kg (or modal_mass_fractions) has " +
                                std::to_string(effective_mass_kg.size()) + " entries for " + std::to_string(M) +
                                " modes");
  if (!(total_mass_kg > 0.0) || !std::isfinite(total_mass_kg))
    throw std::invalid_argument("specimen.total_mass_kg = " + check::format_value(total_mass_kg) + " must be > 0");
  double sum = 0.0;
  for (std::size_t m = 0; m < M; ++m) {
    if (!(frequency_hz[m] > 0.0) || !std::isfinite(frequency_hz[m]))
      throw std::invalid_argument("specimen.modal_frequencies_hz has " + check::format_value(frequency_hz[m]) +
                                  ": a mode's frequency must be > 0 Hz");
    if (!(damping_ratio[m] >= 0.0 && damping_ratio[m] < 1.0))
      throw std::invalid_argument("specimen.modal_damping_ratios has " + check::format_value(damping_ratio[m]) +
                                  ": a mode's damping ratio must be in [0, 1)");
    if (!(effective_mass_kg[m] > 0.0) || !std::isfinite(effective_mass_kg[m]))
      throw std::invalid_argument("specimen.modal_masses_kg has " + check::format_value(effective_mass_kg[m]) +
                                  " kg: a mode's effective mass must be > 0");
    sum += effective_mass_kg[m];
  }
  if (sum > total_mass_kg * (1.0 + 1e-9))  // fractions written to 10 digits sum to 1 within that
    throw std::invalid_argument("specimen.modal_masses_kg sum to " + check::format_value(sum) +
                                " kg, more than specimen.total_mass_kg = " + check::format_value(total_mass_kg) +
                                " kg: the modes' effective masses cannot exceed the total");
  if (residues.rows() != static_cast<Eigen::Index>(outputs.size()) ||
      (residues.rows() > 0 && residues.cols() != static_cast<Eigen::Index>(M)))
    throw std::invalid_argument("specimen.modal_residues is " + dims(residues) + ", expected " +
                                std::to_string(outputs.size()) + "x" + std::to_string(M) +
                                " (one row per output in specimen.outputs, one column per mode)");
  if (table < 0 || table >= n_tables)
    throw std::invalid_argument("specimen.attached_to: table" + std::to_string(table + 1) +
                                " does not exist (array.tables = " + std::to_string(n_tables) + ")");
}

Specimen ModalSpecimen::to_specimen() const {
  const auto M = static_cast<Eigen::Index>(frequency_hz.size());
  Specimen s;
  for (Eigen::Index m = 0; m < M; ++m) s.dof_names.push_back("mode" + std::to_string(m + 1));
  s.attachment_tables = {table};
  s.attachment_names = {"table" + std::to_string(table + 1)};
  s.mass_kg = Eigen::MatrixXd::Zero(M, M);
  s.stiffness_n_per_m = Eigen::MatrixXd::Zero(M + 1, M + 1);
  s.damping_n_s_per_m = Eigen::MatrixXd::Zero(M + 1, M + 1);
  double residual = total_mass_kg;
  for (Eigen::Index m = 0; m < M; ++m) {
    const auto k = static_cast<std::size_t>(m);
    const double mm = effective_mass_kg[k], w = 2.0 * std::numbers::pi * frequency_hz[k];
    s.mass_kg(m, m) = mm;
    // A spring and a damper between oscillator m and the table (the boundary DOF, index M).
    for (auto [mat, v] : {std::pair{&s.stiffness_n_per_m, mm * w * w}, std::pair{&s.damping_n_s_per_m, 2.0 * damping_ratio[k] * mm * w}}) {
      (*mat)(m, m) += v;
      (*mat)(M, M) += v;
      (*mat)(m, M) -= v;
      (*mat)(M, m) -= v;
    }
    residual -= mm;
  }
  s.boundary_mass_kg = {std::max(0.0, residual)};
  // Point j: x_b + sum_m r_jm (q_m - x_b).
  s.output_names = outputs;
  s.output_matrix = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(outputs.size()), M + 1);
  for (Eigen::Index j = 0; j < s.output_matrix.rows(); ++j) {
    s.output_matrix.row(j).head(M) = residues.row(j);
    s.output_matrix(j, M) = 1.0 - residues.row(j).sum();
  }
  return s;
}

}  // namespace shakearray
