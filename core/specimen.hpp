#pragma once
// The specimen: a linear structure with interior degrees of freedom q (which carry mass)
// and boundary degrees of freedom x_b, each rigidly attached to one table's displacement.
//
//   M q'' + C_ii q' + K_ii q + C_ib x_b' + K_ib x_b = 0
//   force of the specimen on boundary DOF b:  f_b = -(K_bi q + K_bb x_b + C_bi q' + C_bb x_b')
//
// K and C are (n + n_b) x (n + n_b), ordered [interior..., boundary...]; M is n x n
// (boundary DOFs are massless: their mass belongs to the table). Units: q in m, M in kg,
// K in N/m, C in N s/m.
//
// The paper's specimen (eqs. 4-6) is the "lumped" case: one mass M_p tied to each
// attached table by a spring k and a damper c. Convention (docs/architecture.md): the natural
// frequency f_p and damping ratio zeta_p a user gives are those of the specimen mode with
// the tables held still, so with n_a attached tables
//   (2 pi f_p)^2 = n_a k / M_p,     n_a c / M_p = 2 zeta_p (2 pi f_p),  i.e. c = 2 zeta_p sqrt(k M_p / n_a).
// For the paper's two tables this is (2 pi f_p)^2 = 2k/M_p and c = zeta_p sqrt(2 k M_p);
// for one table it is the classic single-DOF oscillator on a table, c = 2 zeta_p sqrt(k M_p).

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "shakearray/core/param_table.hpp"

namespace shakearray {

struct Specimen {
  std::vector<std::string> dof_names;         // interior DOFs, size n
  std::vector<std::string> attachment_names;  // boundary DOFs, size n_b
  std::vector<int> attachment_tables;         // table index (0-based) of each boundary DOF
  Eigen::MatrixXd mass_kg;                    // n x n
  Eigen::MatrixXd stiffness_n_per_m;          // (n+n_b) x (n+n_b)
  Eigen::MatrixXd damping_n_s_per_m;          // (n+n_b) x (n+n_b)
  /// A rigid mass at each boundary DOF [kg] (empty: none), moving with its table: a modal
  /// specimen's residual mass, the part of its total that no listed mode carries.
  std::vector<double> boundary_mass_kg;
  /// Named response points (a modal specimen's measured floors): displacement of point j =
  /// output_matrix.row(j) [q; x_b]; the plant reports each one's displacement and absolute
  /// acceleration, and the time view logs the acceleration.
  std::vector<std::string> output_names;
  Eigen::MatrixXd output_matrix;  // outputs x (n + n_b)

  [[nodiscard]] int interior_dofs() const noexcept { return static_cast<int>(dof_names.size()); }
  [[nodiscard]] int boundary_dofs() const noexcept { return static_cast<int>(attachment_tables.size()); }
  [[nodiscard]] bool empty() const noexcept { return interior_dofs() == 0 && boundary_dofs() == 0; }
  /// The rigid boundary mass on table `table` [kg].
  [[nodiscard]] double boundary_mass_on(int table) const noexcept {
    double m = 0.0;
    for (std::size_t b = 0; b < boundary_mass_kg.size() && b < attachment_tables.size(); ++b)
      if (attachment_tables[b] == table) m += boundary_mass_kg[b];
    return m;
  }
  /// Throws std::invalid_argument naming what is wrong: sizes, symmetry, a non-positive
  /// definite mass matrix, negative stiffness or damping eigenvalues, a table out of range.
  void validate(int n_tables) const;
};

/// The paper's specimen: one mass tied to each listed table by spring k and damper c.
struct LumpedSpecimen {
  double mass_kg = 12000.0;
  double natural_frequency_hz = 9.0;  // tables held still (see the convention above)
  double damping_ratio = 0.03;
  std::vector<int> tables{0, 1};  // 0-based indices of the attached tables

  /// k and c from the convention above [N/m], [N s/m].
  [[nodiscard]] double stiffness_n_per_m() const noexcept;
  [[nodiscard]] double damping_n_s_per_m() const noexcept;
  /// [specimen]'s lumped keys: mass_kg, natural_frequency_hz, damping_ratio.
  [[nodiscard]] static const ParamTable<LumpedSpecimen>& table();
  void validate(int n_tables) const;
  [[nodiscard]] Specimen to_specimen() const;
};

/// A specimen given by its modes on one table (what `identify` fits from its base and floor
/// accelerations), realized exactly as parallel oscillators: mode m is a mass m_m (its
/// effective modal mass) on a spring m_m w_m^2 and a damper 2 zeta_m m_m w_m to the table,
/// and the rest of the total mass, M - sum m_m, moves rigidly with the table. The relative
/// displacement eta_m of oscillator m obeys eta'' + 2 zeta w eta' + w^2 eta = -a_table, the
/// modal equation of a classically damped structure, and the table feels the structure's
/// base shear. A response point j moves by x_table + sum_m r_jm eta_m, r_jm = phi_jm Gamma_m
/// (the residues of identify's modal fit: a_j / a_b = 1 - sum_m r_jm s^2 / (s^2 + 2 zeta w s
/// + w^2)).
struct ModalSpecimen {
  double total_mass_kg = 12000.0;
  std::vector<double> frequency_hz, damping_ratio, effective_mass_kg;  // per mode
  std::vector<std::string> outputs;                                     // response points
  Eigen::MatrixXd residues;                                             // outputs x modes
  int table = 0;                                                        // 0-based
  /// Throws std::invalid_argument naming the key: sizes, frequencies, damping ratios in
  /// [0, 1), effective masses > 0 that sum to at most the total.
  void validate(int n_tables) const;
  [[nodiscard]] Specimen to_specimen() const;
};

}  // namespace shakearray
