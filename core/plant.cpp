#include "shakearray/core/plant.hpp"

#include <numbers>
#include <stdexcept>
#include <tuple>

#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::string table_name(int i) { return "table" + std::to_string(i + 1); }
}  // namespace

std::vector<StateBlock> plant_state_blocks(const ModelParams& params) {
  std::vector<StateBlock> blocks;
  const int N = params.n_tables();
  if (params.lti) {
    blocks = params.lti->blocks;
    const Eigen::Index specimen = 2 * params.specimen.interior_dofs();
    if (specimen > 0) blocks.push_back({params.lti->sys.nx(), specimen});
    return blocks;
  }
  for (int i = 0; i < N; ++i) blocks.push_back({plant_state(i, PlantState::kDisplacement), kStatesPerTable});
  const Eigen::Index specimen = 2 * params.specimen.interior_dofs();
  if (specimen > 0) blocks.push_back({static_cast<Eigen::Index>(N) * kStatesPerTable, specimen});
  return blocks;
}

namespace {
StateSpace lti_plant_state_space(const ModelParams& params, PlantDelay delay);

// The specimen's named response points (Specimen::output_names): displacement and absolute
// acceleration of each, from [q; x_b] and their second derivatives (q'' a row of A, the
// boundary's the table's acceleration output), appended to the outputs.
void add_specimen_points(StateSpace& s, const Specimen& sp, int N, Eigen::Index q0) {
  const Eigen::Index n = sp.interior_dofs(), qd0 = q0 + n;
  for (Eigen::Index j = 0; j < sp.output_matrix.rows(); ++j) {
    Eigen::RowVectorXd x = Eigen::RowVectorXd::Zero(s.nx()), a = Eigen::RowVectorXd::Zero(s.nx()),
                       ad = Eigen::RowVectorXd::Zero(s.nu());
    for (Eigen::Index d = 0; d < n; ++d) {
      const double c = sp.output_matrix(j, d);
      x(q0 + d) += c;
      a += c * s.A.row(qd0 + d);
    }
    for (Eigen::Index b = 0; b < sp.boundary_dofs(); ++b) {
      const double c = sp.output_matrix(j, n + b);
      const int tb = sp.attachment_tables[static_cast<std::size_t>(b)];
      x += c * s.C.row(plant_output(tb, PlantOutput::kDisplacement));
      a += c * s.C.row(plant_output(tb, PlantOutput::kAcceleration));
      ad += c * s.D.row(plant_output(tb, PlantOutput::kAcceleration));
    }
    const std::string name = "specimen." + sp.output_names[static_cast<std::size_t>(j)];
    for (const auto& [row, d, what, unit] :
         {std::tuple{x, Eigen::RowVectorXd(Eigen::RowVectorXd::Zero(s.nu())), ".displacement", "m"},
          std::tuple{a, ad, ".acceleration", "m/s^2"}}) {
      s.C.conservativeResize(s.C.rows() + 1, Eigen::NoChange);
      s.D.conservativeResize(s.D.rows() + 1, Eigen::NoChange);
      s.C.row(s.C.rows() - 1) = row;
      s.D.row(s.D.rows() - 1) = d;
      s.outputs.push_back({name + what, unit});
    }
  }
  (void)N;
}
}  // namespace

StateSpace plant_state_space(const ModelParams& params, PlantDelay delay) {
  if (params.lti) return lti_plant_state_space(params, delay);
  const int N = params.n_tables();
  const Specimen& sp = params.specimen;
  const Eigen::Index n = sp.interior_dofs();
  const Eigen::Index nb = sp.boundary_dofs();
  const Eigen::Index nx = static_cast<Eigen::Index>(N) * kStatesPerTable + 2 * n;
  const Eigen::Index ny = static_cast<Eigen::Index>(N) * kOutputsPerTable + n;
  const Eigen::Index q0 = static_cast<Eigen::Index>(N) * kStatesPerTable;  // first q_j
  const Eigen::Index qd0 = q0 + n;                                         // first q_j'

  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(nx, nx);
  s.B = Eigen::MatrixXd::Zero(nx, N);
  s.C = Eigen::MatrixXd::Zero(ny, nx);
  s.D = Eigen::MatrixXd::Zero(ny, N);

  // Table, hydraulics, valve, sensor.
  for (int i = 0; i < N; ++i) {
    const TableParams& t = params.tables[static_cast<std::size_t>(i)];
    const auto X = plant_state(i, PlantState::kDisplacement), V = plant_state(i, PlantState::kVelocity),
               P = plant_state(i, PlantState::kDeltaP), XV = plant_state(i, PlantState::kSpool),
               XVD = plant_state(i, PlantState::kSpoolRate), XS = plant_state(i, PlantState::kSensor),
               XSD = plant_state(i, PlantState::kSensorRate), PS = plant_state(i, PlantState::kPressureSensor),
               PSD = plant_state(i, PlantState::kPressureSensorRate);
    const double c_h = 4.0 * t.bulk_modulus_pa / t.oil_volume_m3;
    const double wv = kTwoPi * t.valve.natural_frequency_hz, zv = t.valve.damping_ratio;
    const double ws = kTwoPi * t.sensor.natural_frequency_hz, zs = t.sensor.damping_ratio;

    const double mt = t.mass_kg + sp.boundary_mass_on(i);  // a rigid part of the specimen moves with the table
    s.A(X, V) = 1.0;
    s.A(V, P) = t.piston_area_m2 / mt;
    s.A(P, XV) = c_h * t.flow_gain_m3_per_s;
    s.A(P, P) = -c_h * t.total_flow_pressure_coefficient();
    s.A(P, V) = -c_h * t.piston_area_m2;
    s.A(XV, XVD) = 1.0;
    s.A(XVD, XV) = -wv * wv;
    s.A(XVD, XVD) = -2.0 * zv * wv;
    s.B(XVD, i) = wv * wv;
    s.A(XS, XSD) = 1.0;
    s.A(XSD, X) = ws * ws;
    s.A(XSD, XS) = -ws * ws;
    s.A(XSD, XSD) = -2.0 * zs * ws;
    s.A(PS, PSD) = 1.0;
    s.A(PSD, P) = ws * ws;
    s.A(PSD, PS) = -ws * ws;
    s.A(PSD, PSD) = -2.0 * zs * ws;
  }

  // Specimen. Generalized coordinates z = [q; x_b], with x_b the displacement of the
  // table each boundary DOF is attached to: z = T xi maps plant states to z.
  if (n + nb > 0) {
    Eigen::MatrixXd Tz = Eigen::MatrixXd::Zero(n + nb, nx), Tzd = Eigen::MatrixXd::Zero(n + nb, nx);
    for (Eigen::Index j = 0; j < n; ++j) {
      Tz(j, q0 + j) = 1.0;
      Tzd(j, qd0 + j) = 1.0;
    }
    for (Eigen::Index b = 0; b < nb; ++b) {
      const int tb = sp.attachment_tables[static_cast<std::size_t>(b)];
      Tz(n + b, plant_state(tb, PlantState::kDisplacement)) = 1.0;
      Tzd(n + b, plant_state(tb, PlantState::kVelocity)) = 1.0;
    }
    // Elastic and damping forces on every generalized coordinate: -(K z + C z').
    const Eigen::MatrixXd force = -(sp.stiffness_n_per_m * Tz + sp.damping_n_s_per_m * Tzd);
    if (n > 0) {
      const Eigen::MatrixXd Minv = sp.mass_kg.llt().solve(Eigen::MatrixXd::Identity(n, n));
      s.A.block(q0, qd0, n, n).setIdentity();
      s.A.middleRows(qd0, n) += Minv * force.topRows(n);
    }
    for (Eigen::Index b = 0; b < nb; ++b) {
      const int tb = sp.attachment_tables[static_cast<std::size_t>(b)];
      const double mt = params.tables[static_cast<std::size_t>(tb)].mass_kg + sp.boundary_mass_on(tb);
      s.A.row(plant_state(tb, PlantState::kVelocity)) += force.row(n + b) / mt;
    }
  }

  // Outputs.
  for (int i = 0; i < N; ++i) {
    const TableParams& t = params.tables[static_cast<std::size_t>(i)];
    const double ws = kTwoPi * t.sensor.natural_frequency_hz, zs = t.sensor.damping_ratio;
    const auto X = plant_state(i, PlantState::kDisplacement), V = plant_state(i, PlantState::kVelocity),
               P = plant_state(i, PlantState::kDeltaP), XS = plant_state(i, PlantState::kSensor),
               XSD = plant_state(i, PlantState::kSensorRate);
    s.C(plant_output(i, PlantOutput::kMeasuredDisplacement), XS) = 1.0;
    s.C(plant_output(i, PlantOutput::kMeasuredVelocity), XSD) = 1.0;
    const auto MA = plant_output(i, PlantOutput::kMeasuredAcceleration);
    s.C(MA, X) = ws * ws;
    s.C(MA, XS) = -ws * ws;
    s.C(MA, XSD) = -2.0 * zs * ws;
    s.C.row(plant_output(i, PlantOutput::kAcceleration)) = s.A.row(V);
    s.C(plant_output(i, PlantOutput::kDisplacement), X) = 1.0;
    s.C(plant_output(i, PlantOutput::kVelocity), V) = 1.0;
    s.C(plant_output(i, PlantOutput::kActuatorForce), P) = t.piston_area_m2;
    s.C(plant_output(i, PlantOutput::kDeltaP), P) = 1.0;
    s.C(plant_output(i, PlantOutput::kMeasuredDeltaP), plant_state(i, PlantState::kPressureSensor)) = 1.0;
    s.C(plant_output(i, PlantOutput::kMeasuredForce), plant_state(i, PlantState::kPressureSensor)) = t.piston_area_m2;
  }
  for (Eigen::Index j = 0; j < n; ++j) s.C(static_cast<Eigen::Index>(N) * kOutputsPerTable + j, q0 + j) = 1.0;

  // Names and units.
  for (int i = 0; i < N; ++i) {
    const std::string tn = table_name(i);
    for (const auto& [name, unit] :
         std::initializer_list<std::pair<const char*, const char*>>{{"displacement", "m"},
                                                                    {"velocity", "m/s"},
                                                                    {"delta_p", "Pa"},
                                                                    {"spool", "1"},
                                                                    {"spool_rate", "1/s"},
                                                                    {"sensor_displacement", "m"},
                                                                    {"sensor_velocity", "m/s"},
                                                                    {"sensor_delta_p", "Pa"},
                                                                    {"sensor_delta_p_rate", "Pa/s"}})
      s.states.push_back({tn + "." + name, unit});
  }
  for (Eigen::Index j = 0; j < n; ++j)
    s.states.push_back({"specimen." + sp.dof_names[static_cast<std::size_t>(j)] + ".displacement", "m"});
  for (Eigen::Index j = 0; j < n; ++j)
    s.states.push_back({"specimen." + sp.dof_names[static_cast<std::size_t>(j)] + ".velocity", "m/s"});
  for (int i = 0; i < N; ++i) s.inputs.push_back({table_name(i) + ".valve_drive", "1"});
  for (int i = 0; i < N; ++i) {
    const std::string tn = table_name(i);
    for (const auto& [name, unit] :
         std::initializer_list<std::pair<const char*, const char*>>{{"measured_displacement", "m"},
                                                                    {"measured_velocity", "m/s"},
                                                                    {"measured_acceleration", "m/s^2"},
                                                                    {"acceleration", "m/s^2"},
                                                                    {"displacement", "m"},
                                                                    {"velocity", "m/s"},
                                                                    {"actuator_force", "N"},
                                                                    {"delta_p", "Pa"},
                                                                    {"measured_delta_p", "Pa"},
                                                                    {"measured_force", "N"}})
      s.outputs.push_back({tn + "." + name, unit});
  }
  for (Eigen::Index j = 0; j < n; ++j)
    s.outputs.push_back({"specimen." + sp.dof_names[static_cast<std::size_t>(j)] + ".displacement", "m"});
  add_specimen_points(s, sp, N, q0);
  s.check_dimensions();
  return s;
}

namespace {

// The plant output names and units per table, in PlantOutput order.
constexpr std::pair<const char*, const char*> kOutputNames[] = {
    {"measured_displacement", "m"}, {"measured_velocity", "m/s"}, {"measured_acceleration", "m/s^2"},
    {"acceleration", "m/s^2"},      {"displacement", "m"},        {"velocity", "m/s"},
    {"actuator_force", "N"},        {"delta_p", "Pa"},            {"measured_delta_p", "Pa"},
    {"measured_force", "N"}};

StateSpace lti_plant_state_space(const ModelParams& params, PlantDelay delay) {
  const LtiTables& lt = *params.lti;
  const int N = params.n_tables();
  // The tables' model, each command through its Pade delay in the continuous view.
  StateSpace T = lt.sys;
  if (delay == PlantDelay::kPade) {
    std::vector<StateSpace> front;
    for (int i = 0; i < N; ++i) {
      StateSpace d = pade_delay(lt.delay_s[static_cast<std::size_t>(i)], lt.delay_pade_order)
                         .realize(table_name(i) + ".delay");
      front.push_back(named(std::move(d), {T.inputs[static_cast<std::size_t>(i)]}, {T.inputs[static_cast<std::size_t>(i)]}));
    }
    if (lt.coupled)
      for (int i = 0; i < N; ++i)
        front.push_back(named(gain(1.0), {T.inputs[static_cast<std::size_t>(N + i)]},
                              {T.inputs[static_cast<std::size_t>(N + i)]}));
    T = series(append(front), T);
  }
  const Specimen& sp = params.specimen;
  const Eigen::Index nt = T.nx(), n = sp.interior_dofs(), nb = sp.boundary_dofs();
  const Eigen::Index nx = nt + 2 * n, q0 = nt, qd0 = nt + n;
  const Eigen::Index ny = static_cast<Eigen::Index>(N) * kOutputsPerTable + n;
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(nx, nx);
  s.B = Eigen::MatrixXd::Zero(nx, N);
  s.C = Eigen::MatrixXd::Zero(ny, nx);
  s.D = Eigen::MatrixXd::Zero(ny, N);
  s.A.topLeftCorner(nt, nt) = T.A;
  s.B.topRows(nt) = T.B.leftCols(N);
  // Each table's displacement and velocity as rows over the plant's states (no feedthrough:
  // LtiTables::validate holds the displacement to relative degree 2).
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(N, nx), V = Eigen::MatrixXd::Zero(N, nx);
  for (int i = 0; i < N; ++i) {
    X.row(i).head(nt) = T.C.row(lt.displacement[static_cast<std::size_t>(i)]);
    const Eigen::Index v = lt.velocity[static_cast<std::size_t>(i)];
    if (v >= 0)
      V.row(i).head(nt) = T.C.row(v);
    else
      V.row(i) = X.row(i) * s.A;
  }
  // The specimen, on the tables' displacements and velocities; its forces on the tables
  // move them through the compliance inputs.
  Eigen::MatrixXd table_force = Eigen::MatrixXd::Zero(N, nx);  // force of the specimen on table i
  if (n + nb > 0) {
    Eigen::MatrixXd Tz = Eigen::MatrixXd::Zero(n + nb, nx), Tzd = Eigen::MatrixXd::Zero(n + nb, nx);
    for (Eigen::Index j = 0; j < n; ++j) {
      Tz(j, q0 + j) = 1.0;
      Tzd(j, qd0 + j) = 1.0;
    }
    for (Eigen::Index b = 0; b < nb; ++b) {
      const int tb = sp.attachment_tables[static_cast<std::size_t>(b)];
      Tz.row(n + b) = X.row(tb);
      Tzd.row(n + b) = V.row(tb);
    }
    const Eigen::MatrixXd force = -(sp.stiffness_n_per_m * Tz + sp.damping_n_s_per_m * Tzd);
    if (n > 0) {
      const Eigen::MatrixXd Minv = sp.mass_kg.llt().solve(Eigen::MatrixXd::Identity(n, n));
      s.A.block(q0, qd0, n, n).setIdentity();
      s.A.middleRows(qd0, n) += Minv * force.topRows(n);
    }
    for (Eigen::Index b = 0; b < nb; ++b)
      table_force.row(sp.attachment_tables[static_cast<std::size_t>(b)]) += force.row(n + b);
    if (lt.coupled) {
      for (int i = 0; i < N; ++i)
        if (sp.boundary_mass_on(i) > 0.0)
          throw std::invalid_argument("specimen: a rigid mass of " + check::format_value(sp.boundary_mass_on(i)) +
                                      " kg on table" + std::to_string(i + 1) +
                                      " (a modal specimen's mass beyond its modes' effective masses) cannot ride a "
                                      "compliant black-box table: give modal masses that sum to the total");
      s.A.topRows(nt) += T.B.rightCols(N) * table_force;
    }
  }
  for (int i = 0; i < N; ++i) {
    const Eigen::Index a = lt.acceleration[static_cast<std::size_t>(i)];
    Eigen::RowVectorXd acc, acc_d;
    if (a >= 0) {
      acc = Eigen::RowVectorXd::Zero(nx);
      acc.head(nt) = T.C.row(a);
      acc_d = T.D.row(a).head(N);
      if (lt.coupled) acc += T.D.row(a).tail(N) * table_force;
    } else {
      acc = V.row(i) * s.A;
      acc_d = V.row(i) * s.B;
    }
    const auto row = [&](PlantOutput o) { return plant_output(i, o); };
    for (PlantOutput o : {PlantOutput::kMeasuredDisplacement, PlantOutput::kDisplacement}) s.C.row(row(o)) = X.row(i);
    for (PlantOutput o : {PlantOutput::kMeasuredVelocity, PlantOutput::kVelocity}) s.C.row(row(o)) = V.row(i);
    for (PlantOutput o : {PlantOutput::kMeasuredAcceleration, PlantOutput::kAcceleration}) {
      s.C.row(row(o)) = acc;
      s.D.row(row(o)) = acc_d;
    }
    // The force the table applies to the specimen: the elastic and damping forces, and the
    // rigid part's inertia.
    const double m0 = sp.boundary_mass_on(i);
    for (PlantOutput o : {PlantOutput::kActuatorForce, PlantOutput::kMeasuredForce}) {
      s.C.row(row(o)) = -table_force.row(i) + m0 * acc;
      s.D.row(row(o)) = m0 * acc_d;
    }
  }
  for (Eigen::Index j = 0; j < n; ++j) s.C(static_cast<Eigen::Index>(N) * kOutputsPerTable + j, q0 + j) = 1.0;
  s.states = T.states;
  for (Eigen::Index j = 0; j < n; ++j)
    s.states.push_back({"specimen." + sp.dof_names[static_cast<std::size_t>(j)] + ".displacement", "m"});
  for (Eigen::Index j = 0; j < n; ++j)
    s.states.push_back({"specimen." + sp.dof_names[static_cast<std::size_t>(j)] + ".velocity", "m/s"});
  for (int i = 0; i < N; ++i) s.inputs.push_back({table_name(i) + ".command", lt.command_unit()});
  for (int i = 0; i < N; ++i)
    for (const auto& [name, unit] : kOutputNames) s.outputs.push_back({table_name(i) + "." + name, unit});
  for (Eigen::Index j = 0; j < n; ++j)
    s.outputs.push_back({"specimen." + sp.dof_names[static_cast<std::size_t>(j)] + ".displacement", "m"});
  add_specimen_points(s, sp, N, q0);
  s.check_dimensions();
  return s;
}

}  // namespace

}  // namespace shakearray
