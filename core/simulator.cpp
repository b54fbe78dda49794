#include "shakearray/core/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "shakearray/core/loop.hpp"
#include "shakearray/core/plant.hpp"
#include "shakearray/core/tvc.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray {

const char* to_string(RunStatus s) noexcept {
  switch (s) {
    case RunStatus::kOk:
      return "ok";
    case RunStatus::kSaturated:
      return "saturated";
    case RunStatus::kInterlock:
      return "interlock tripped";
    case RunStatus::kDiverged:
      return "diverged";
  }
  return "?";
}

Simulator::Simulator(const ModelParams& params, const SimulationOptions& options,
                     std::unique_ptr<Compensator> compensator)
    : params_(params), opt_(options), compensator_(std::move(compensator)) {
  params_.validate();
  opt_.validate();
  n_tables_ = params_.n_tables();
  opt_.safety.validate(n_tables_);
  faults_ = FaultInjector(opt_.safety.faults, n_tables_, opt_.sample_rate_hz);
  need_pressure_ = compensator_ != nullptr;
  for (const InterlockLimit& l : opt_.safety.interlocks)
    need_pressure_ |= l.signal == InterlockSignal::kForce || l.signal == InterlockSignal::kDeltaP;
  for (const SensorFault& f : opt_.safety.faults)
    need_pressure_ |= f.sensor == LoopSignal::kMeasuredDeltaP || f.sensor == LoopSignal::kMeasuredForce;
  tripped_.assign(opt_.safety.interlocks.size() * static_cast<std::size_t>(n_tables_), 0);
  trips_.reserve(tripped_.size());
  ramp_ticks_ = std::max(1LL, std::llround(opt_.safety.stop_ramp_s * opt_.sample_rate_hz));
  after_ticks_ = std::llround(opt_.safety.after_stop_s * opt_.sample_rate_hz);
  const int N = n_tables_;
  T_ = 1.0 / opt_.sample_rate_hz;
  lti_ = params_.lti.has_value();
  if (lti_) {
    if (opt_.valve_flow_nonlinearity)
      throw std::invalid_argument("simulate.valve_flow_nonlinearity needs the hydraulic table model (table.model = \"" +
                                  params_.lti->model + "\" has no valve)");
    for (const SensorFault& f : opt_.safety.faults)
      if (f.sensor == LoopSignal::kMeasuredDeltaP)
        throw std::invalid_argument("fault '" + f.name + "' acts on delta_p, which table.model = \"" +
                                    params_.lti->model + "\" does not have");
    for (const InterlockLimit& l : opt_.safety.interlocks)
      if (l.signal == InterlockSignal::kDeltaP)
        throw std::invalid_argument("interlock '" + l.name + "' watches delta_p, which table.model = \"" +
                                    params_.lti->model + "\" does not have");
    int most = 0;
    for (int i = 0; i < N; ++i) {
      const double ticks = params_.lti->delay_s[static_cast<std::size_t>(i)] / T_;
      // A delay within 1e-9 of a whole tick is that tick (no fraction).
      const double whole = std::abs(ticks - std::round(ticks)) < 1e-9 ? std::round(ticks) : std::floor(ticks);
      input_delay_.push_back(opt_.delay_samples + static_cast<int>(whole));
      fractional_ |= ticks - whole > 1e-9;
      most = std::max(most, input_delay_.back());
    }
    ring_ = Eigen::MatrixXd::Zero(N, most + 2);
    u_old_.setZero(N);
    du_.setZero(N);
    motion_.setZero(2 * N);
  }
  before_ = plant_terms(params_, &C_meas_, &C_log_, &A_, &B_);
  feedthrough_ = lti_ && before_.D_meas.cwiseAbs().maxCoeff() > 0.0;
  balance_ = balancing_scale(A_);
  const Eigen::Index nx = A_.rows();
  const LoopSignalLayout layout = loop_signal_layout(N, params_.control_gains(), params_.compensator_sensor_errors);
  K_ref_ = layout.tvc_reference;
  K_fb_ = layout.tvc_feedback;
  S_ref_ = layout.from_reference;
  S_meas_ = layout.from_measurement;
  const auto sparse = [](const Eigen::MatrixXd& m) { return SparseRows(Sparse(m.sparseView(0.0, 0.0))); };
  K_ref_sparse_ = sparse(K_ref_);
  K_fb_sparse_ = sparse(K_fb_);
  S_ref_sparse_ = sparse(S_ref_);
  S_meas_sparse_ = sparse(S_meas_);
  // The compensator's signals S_ref r + S_meas y in one SIMD product where that pays (a few
  // tables). TVC's law stays sparse: N rows of about 5 entries each, where a dense product
  // never pays (dense_product_pays).
  Eigen::MatrixXd sig(S_ref_.rows(), S_ref_.cols() + S_meas_.cols());
  sig << S_ref_, S_meas_;
  if (dense_product_pays(sig)) signals_kernel_ = DenseKernel(S_ref_, S_meas_);
  for (auto* v : {&x_, &xt_, &k1_, &k2_, &k3_, &k4_}) v->setZero(nx);
  y_.setZero(kMeasurementsPerTable * N);
  r_.setZero(kReferencesPerTable * N);
  logv_.setZero(3 * N);
  u_.setZero(N);
  u_applied_.setZero(N);
  delay_line_ = Eigen::MatrixXd::Zero(N, opt_.delay_samples + 1);
  signals_.setZero(N * kLoopSignalsPerTable);
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < kChannelsPerTable; ++c) channels_.push_back(channel_name(i, static_cast<Channel>(c)));
  // then the specimen's named points (a modal specimen's floors), absolute acceleration
  for (const std::string& name : params_.specimen.output_names)
    channels_.push_back("specimen." + name + ".acceleration_m_s2");
  points_.setZero(static_cast<Eigen::Index>(params_.specimen.output_names.size()));
  outputs_.setZero(y_.size() + logv_.size() + points_.size());
  block_.assign(kBlockRows * channels_.size(), 0.0);
  for (auto* b : {&ref_a_, &ref_v_, &ref_d_}) b->assign(kBlockRows * static_cast<std::size_t>(N), 0.0);
  correction_.assign(static_cast<std::size_t>(N), 0.0);
  command_correction_.assign(static_cast<std::size_t>(N * kCommandPerTable), 0.0);
  command_shift_.setZero(N * kCommandPerTable);
  shapes_command_ = compensator_ && (compensator_->ports() & kCommandPort) != 0;
}

Simulator::PlantTerms Simulator::plant_terms(const ModelParams& p, Eigen::MatrixXd* C_meas, Eigen::MatrixXd* C_log,
                                             Eigen::MatrixXd* A, Eigen::MatrixXd* B) const {
  const int N = p.n_tables();
  const StateSpace plant = plant_state_space(p, PlantDelay::kNone);
  std::vector<int> input_block;
  for (int i = 0; i < N; ++i) input_block.push_back(p.lti ? p.lti->command_block[static_cast<std::size_t>(i)] : i);
  PlantTerms t;
  t.step = ZohStep(plant, T_, plant_state_blocks(p), input_block);
  if (p.lti) {
    // Gamma = Gamma_tail + Gamma_head: a delay of (m + phi) T holds the drive of the tick
    // before over the first phi T of each period, int_{(1 - phi) T}^{T}, and this tick's
    // drive over the rest, int_0^{(1 - phi) T} = Gamma((1 - phi) T).
    t.gamma_head = Eigen::MatrixXd::Zero(plant.nx(), N);
    for (int i = 0; i < N; ++i) {
      const double ticks = p.lti->delay_s[static_cast<std::size_t>(i)] / T_;
      const double phi = ticks - std::floor(ticks);
      if (std::abs(ticks - std::round(ticks)) < 1e-9 || phi <= 1e-9) continue;
      StateSpace col = plant;
      col.B = plant.B.col(i);
      col.C.resize(0, plant.nx());
      col.D.resize(0, 1);
      col.inputs = {plant.inputs[static_cast<std::size_t>(i)]};
      col.outputs.clear();
      t.gamma_head.col(i) = t.step.gamma().col(i) - discretize_zoh(col, (1.0 - phi) * T_).Gamma;
    }
    const LoopSignalLayout lay = loop_signal_layout(N, p.control_gains());
    t.D_meas.resize(static_cast<Eigen::Index>(lay.measured_outputs.size()), N);
    for (std::size_t k = 0; k < lay.measured_outputs.size(); ++k)
      t.D_meas.row(static_cast<Eigen::Index>(k)) = plant.D.row(lay.measured_outputs[k]);
    t.D_log = Eigen::MatrixXd::Zero(3 * N, N);
    Eigen::MatrixXd motion(2 * N, plant.nx());
    for (int i = 0; i < N; ++i) {
      t.D_log.row(3 * i) = plant.D.row(plant_output(i, PlantOutput::kAcceleration));
      motion.row(2 * i) = plant.C.row(plant_output(i, PlantOutput::kDisplacement));
      motion.row(2 * i + 1) = plant.C.row(plant_output(i, PlantOutput::kVelocity));
    }
    t.C_motion = motion.sparseView(0.0, 0.0);
  }
  *A = plant.A;
  *B = plant.B;
  *C_meas = loop_signal_layout(N, p.control_gains()).measurement_matrix(plant);
  C_log->resize(3 * N, plant.nx());
  for (int i = 0; i < N; ++i) {
    C_log->row(3 * i) = plant.C.row(plant_output(i, PlantOutput::kAcceleration));
    C_log->row(3 * i + 1) = plant.C.row(plant_output(i, PlantOutput::kActuatorForce));
    C_log->row(3 * i + 2) = plant.C.row(plant_output(i, PlantOutput::kDeltaP));
    const TableParams& tp = p.tables[static_cast<std::size_t>(i)];
    t.area.push_back(tp.piston_area_m2);
    t.flow_coeff.push_back(4.0 * tp.bulk_modulus_pa / tp.oil_volume_m3 * tp.flow_gain_m3_per_s);
  }
  const Specimen& sp = p.specimen;
  t.C_points.resize(static_cast<Eigen::Index>(sp.output_names.size()), plant.nx());
  t.D_points.resize(t.C_points.rows(), N);
  for (std::size_t j = 0; j < sp.output_names.size(); ++j) {
    const Eigen::Index o = plant.output_index("specimen." + sp.output_names[j] + ".acceleration");
    t.C_points.row(static_cast<Eigen::Index>(j)) = plant.C.row(o);
    t.D_points.row(static_cast<Eigen::Index>(j)) = plant.D.row(o);
  }
  const auto sparse = [](const Eigen::MatrixXd& m) -> Sparse { return m.sparseView(0.0, 0.0); };
  t.A = sparse(*A);
  t.B = sparse(*B);
  t.C_meas = sparse(*C_meas);
  t.C_log = sparse(*C_log);
  // The output rows in one dense SIMD product where that pays: a few tables, or a black-box
  // table, whose measured rows read most of its block (its derivatives, the specimen's force).
  Eigen::MatrixXd out(C_meas->rows() + C_log->rows() + t.C_points.rows(), plant.nx());
  out << *C_meas, *C_log, t.C_points;
  if (dense_product_pays(out)) t.outputs = DenseKernel(out);
  return t;
}

void Simulator::change_plant_at(double t_s, const ModelParams& after) {
  if (!(t_s >= 0.0) || !std::isfinite(t_s))
    throw std::invalid_argument("change_plant_at: the time " + check::format_value(t_s) + " s must be >= 0");
  ModelParams a = after;
  a.validate();
  if (a.lti.has_value() != lti_ || (lti_ && (a.lti->sys.nx() != params_.lti->sys.nx() ||
                                              a.lti->delay_s != params_.lti->delay_s)))
    throw std::invalid_argument(
        "change_plant_at: the plant after the change must be of the same table model, with the same states and delays");
  if (a.n_tables() != n_tables_ || a.specimen.interior_dofs() != params_.specimen.interior_dofs() ||
      a.specimen.boundary_dofs() != params_.specimen.boundary_dofs())
    throw std::invalid_argument(
        "change_plant_at: the plant after the change must have the same tables and specimen degrees of freedom");
  Eigen::MatrixXd cm, cl, A, B;
  after_ = std::make_unique<PlantTerms>(plant_terms(a, &cm, &cl, &A, &B));
  change_at_s_ = t_s;
}

void Simulator::reset() noexcept {
  changed_ = false;
  x_.setZero();
  u_.setZero();
  u_applied_.setZero();
  delay_line_.setZero();
  delay_head_ = 0;
  if (lti_) {
    ring_.setZero();
    ring_head_ = 0;
    u_old_.setZero();
    motion_.setZero();  // the state is zero
  }
  rng_.seed(opt_.seed);
  normal_.reset();
  faults_.reset();
  std::fill(tripped_.begin(), tripped_.end(), 0);
  trips_.clear();
  stop_ = Stop::kNone;
  if (compensator_) compensator_->reset();
}

double Simulator::stop_gain(long long k) const noexcept {
  switch (stop_) {
    case Stop::kNone:
      return 1.0;
    case Stop::kImmediate:
      return 0.0;
    case Stop::kControlled:
      return std::max(0.0, 1.0 - static_cast<double>(k - stop_tick_ + 1) / static_cast<double>(ramp_ticks_));
  }
  return 0.0;
}

void Simulator::check_interlocks(long long k) noexcept {
  const auto& limits = opt_.safety.interlocks;
  for (std::size_t l = 0; l < limits.size(); ++l) {
    const InterlockLimit& lim = limits[l];
    for (int i = 0; i < n_tables_; ++i) {
      if (lim.table != 0 && lim.table != i + 1) continue;
      char& seen = tripped_[l * static_cast<std::size_t>(n_tables_) + static_cast<std::size_t>(i)];
      if (seen) continue;
      double v = 0.0;
      switch (lim.signal) {
        case InterlockSignal::kStroke:
          v = y_(measurement_index(i, LoopSignal::kMeasuredDisplacement));
          break;
        case InterlockSignal::kVelocity:
          v = y_(measurement_index(i, LoopSignal::kMeasuredVelocity));
          break;
        case InterlockSignal::kAcceleration:
          v = y_(measurement_index(i, LoopSignal::kMeasuredAcceleration));
          break;
        case InterlockSignal::kForce:
          v = y_(measurement_index(i, LoopSignal::kMeasuredForce));
          break;
        case InterlockSignal::kDeltaP:
          v = y_(measurement_index(i, LoopSignal::kMeasuredDeltaP));
          break;
        case InterlockSignal::kDrive:
          v = u_(i);
          break;
        case InterlockSignal::kTrackingError:
          v = r_(reference_index(i, 2)) - y_(measurement_index(i, LoopSignal::kMeasuredDisplacement));
          break;
      }
      if (std::abs(v) <= lim.limit) continue;  // a NaN trips
      seen = 1;
      if (trips_.size() < trips_.capacity()) trips_.push_back({static_cast<int>(l), i, k, v});
      if (lim.action == InterlockAction::kIndicate || stop_ == Stop::kImmediate) continue;
      if (lim.action == InterlockAction::kImmediateStop) {
        stop_ = Stop::kImmediate;
        zero_tick_ = k;
      } else if (stop_ == Stop::kNone) {
        stop_ = Stop::kControlled;
        stop_tick_ = k;
        zero_tick_ = k + ramp_ticks_ - 1;
      } else {
        continue;
      }
      end_tick_ = zero_tick_ + after_ticks_;
    }
  }
}

std::vector<SafetyEvent> Simulator::describe_events(std::size_t ticks) const {
  std::vector<SafetyEvent> out;
  for (std::size_t n = 0; n < faults_.began().size(); ++n) {
    const long long k = faults_.began()[n];
    if (k < 0 || static_cast<std::size_t>(k) >= ticks) continue;
    const SensorFault& f = faults_.fault(n);
    SafetyEvent e;
    e.kind = SafetyEvent::Kind::kFault;
    e.t_s = static_cast<double>(k) * T_;
    e.table = f.table;
    e.name = f.name;
    e.signal = std::string(sensor_name(f.sensor));
    e.detail = std::string(to_string(f.type));
    out.push_back(std::move(e));
  }
  for (const RawEvent& r : trips_) {
    const InterlockLimit& lim = opt_.safety.interlocks[static_cast<std::size_t>(r.interlock)];
    SafetyEvent e;
    e.kind = SafetyEvent::Kind::kInterlock;
    e.t_s = static_cast<double>(r.tick) * T_;
    e.table = r.table + 1;
    e.name = lim.name;
    e.signal = std::string(to_string(lim.signal)) + " [" + std::string(unit_of(lim.signal)) + "]";
    e.value = r.value;
    e.limit = lim.limit;
    e.detail = std::string(to_string(lim.action));
    out.push_back(std::move(e));
  }
  if (compensator_)
    for (const CompensatorEvent& c : compensator_->events()) {
      SafetyEvent e;
      e.kind = SafetyEvent::Kind::kFallback;
      e.t_s = c.t_s;
      e.table = c.table;
      e.name = std::string(compensator_->name());
      e.signal = c.signal;
      e.value = c.value;
      e.limit = c.limit;
      e.detail = c.rule;
      out.push_back(std::move(e));
    }
  std::stable_sort(out.begin(), out.end(), [](const SafetyEvent& a, const SafetyEvent& b) { return a.t_s < b.t_s; });
  return out;
}

double Simulator::quantize(double v, double range) const noexcept {
  if (opt_.adc_bits == 0) return v;
  const double lsb = 2.0 * range / std::ldexp(1.0, opt_.adc_bits);
  const double clipped = std::min(std::max(v, -range), range - lsb);
  return std::round(clipped / lsb) * lsb;
}

void Simulator::derivatives(const PlantTerms& pt, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                            Eigen::VectorXd* xdot) const noexcept {
  xdot->noalias() = pt.A * x;
  xdot->noalias() += pt.B * u;
  for (int i = 0; i < n_tables_; ++i) {
    const double xv = x(plant_state(i, PlantState::kSpool)), p = x(plant_state(i, PlantState::kDeltaP));
    const double q = 1.0 - (xv >= 0.0 ? p : -p) / opt_.supply_pressure_pa;
    (*xdot)(plant_state(i, PlantState::kDeltaP)) +=
        pt.flow_coeff[static_cast<std::size_t>(i)] * xv * (std::sqrt(std::max(0.0, q)) - 1.0);
  }
}

Simulator::TickResult Simulator::tick(std::size_t k, std::size_t slot, bool shared, double* row) noexcept {
  const int N = n_tables_;
  TickResult res;
  // 0. the plant of this tick (change_plant_at)
  bool switched = false;
  if (after_ && !changed_ && static_cast<double>(k) * T_ >= change_at_s_) changed_ = switched = true;
  const PlantTerms& pt = changed_ ? *after_ : before_;
  // A black-box table's motion at t_k was computed after the last step (for the stroke
  // check); again only when the plant, and so its output rows, changed at this tick.
  if (lti_ && switched) motion_.noalias() = pt.C_motion * x_;
  // 1. sensors: m = C_m x (+ noise) (-> ADC); the delta-P sensor (and the load cell, which
  //    sees A_p times the same measured pressure) only when something reads them: a
  //    compensator, or a delta-P or force interlock or fault (its noise is drawn only then)
  if (!pt.outputs.empty()) {
    pt.outputs.apply(x_, &outputs_);
    y_ = outputs_.head(y_.size());
  } else {
    y_.noalias() = pt.C_meas * x_;
  }
  if (lti_) {
    // the drive each table's model felt just before t_k (its delayed drive of the tick before)
    for (int i = 0; i < N; ++i) u_old_(i) = ring_(i, ring_slot(input_delay_[static_cast<std::size_t>(i)] + 1));
    if (feedthrough_) y_.noalias() += pt.D_meas * u_old_;
  }
  for (int i = 0; i < N; ++i) {
    const auto x = measurement_index(i, LoopSignal::kMeasuredDisplacement),
               v = measurement_index(i, LoopSignal::kMeasuredVelocity),
               a = measurement_index(i, LoopSignal::kMeasuredAcceleration),
               p = measurement_index(i, LoopSignal::kMeasuredDeltaP),
               f = measurement_index(i, LoopSignal::kMeasuredForce);
    if (opt_.sensor_noise) {
      y_(x) += opt_.noise_displacement_m * normal_(rng_);
      y_(v) += opt_.noise_velocity_m_s * normal_(rng_);
      y_(a) += opt_.noise_acceleration_m_s2 * normal_(rng_);
    }
    y_(x) = quantize(y_(x), opt_.adc_range_displacement_m);
    y_(v) = quantize(y_(v), opt_.adc_range_velocity_m_s);
    y_(a) = quantize(y_(a), opt_.adc_range_acceleration_m_s2);
    if (need_pressure_ && !lti_) {
      if (opt_.sensor_noise) y_(p) += opt_.noise_delta_p_pa * normal_(rng_);
      y_(p) = quantize(y_(p), opt_.adc_range_delta_p_pa);
      y_(f) = pt.area[static_cast<std::size_t>(i)] * y_(p);
    }
    const std::size_t at = (shared ? 0 : static_cast<std::size_t>(i)) * kBlockRows + slot;
    r_(reference_index(i, 0)) = ref_a_[at];
    r_(reference_index(i, 1)) = ref_v_[at];
    r_(reference_index(i, 2)) = ref_d_[at];
  }
  if (!faults_.empty())
    faults_.apply(k, y_, std::span<const double>(pt.area.data(), pt.area.size()));
  // 2. controller
  K_ref_sparse_.assign(r_.data(), u_.data());
  K_fb_sparse_.subtract(y_.data(), u_.data());
  // 3. compensator, on the loop signals of this tick (loop_signals.hpp)
  if (compensator_) {
    if (!signals_kernel_.empty()) {
      signals_kernel_.apply(r_, y_, &signals_);
    } else {
      S_ref_sparse_.assign(r_.data(), signals_.data());
      S_meas_sparse_.add(y_.data(), signals_.data());
    }
    const LoopSignals in{N, static_cast<double>(k) * T_, T_, std::span<const double>(signals_.data(), signals_.size())};
    compensator_->step_with_command(in, command_correction_, correction_);
    for (int i = 0; i < N; ++i) u_(i) += correction_[static_cast<std::size_t>(i)];
    if (shapes_command_) {
      // The command port: TVC's reference gains on the command's correction.
      for (Eigen::Index j = 0; j < command_shift_.size(); ++j) command_shift_(j) = command_correction_[static_cast<std::size_t>(j)];
      K_ref_sparse_.add(command_shift_.data(), u_.data());
    }
  }
  // interlocks, on what the controller sees, and a stop's drive scaling
  if (!tripped_.empty()) check_interlocks(static_cast<long long>(k));
  if (stop_ != Stop::kNone) u_ *= stop_gain(static_cast<long long>(k));
  // 4. drive: saturation, then the computational delay
  if (opt_.drive_saturation)
    for (int i = 0; i < N; ++i)
      if (std::abs(u_(i)) > opt_.drive_limit) {
        u_(i) = std::copysign(opt_.drive_limit, u_(i));
        res.saturated = true;
      }
  if (lti_) {
    ring_.col(static_cast<Eigen::Index>(ring_head_)) = u_;
    for (int i = 0; i < N; ++i) u_applied_(i) = ring_(i, ring_slot(input_delay_[static_cast<std::size_t>(i)]));
    if (++ring_head_ == static_cast<std::size_t>(ring_.cols())) ring_head_ = 0;
  } else if (opt_.delay_samples == 0) {
    u_applied_ = u_;
  } else {
    delay_line_.col(static_cast<Eigen::Index>(delay_head_)) = u_;
    delay_head_ = (delay_head_ + 1) % static_cast<std::size_t>(delay_line_.cols());
    u_applied_ = delay_line_.col(static_cast<Eigen::Index>(delay_head_));  // the oldest
  }
  // 5. log
  if (!pt.outputs.empty())
    logv_ = outputs_.segment(y_.size(), logv_.size());
  else
    logv_.noalias() = pt.C_log * x_;
  if (feedthrough_) logv_.noalias() += pt.D_log * u_old_;
  for (int i = 0; i < N; ++i) {
    double* c = row + static_cast<std::ptrdiff_t>(i) * kChannelsPerTable;
    c[static_cast<int>(Channel::kReferenceAcceleration)] = r_(reference_index(i, 0));
    c[static_cast<int>(Channel::kReferenceDisplacement)] = r_(reference_index(i, 2));
    c[static_cast<int>(Channel::kDisplacement)] = lti_ ? motion_(2 * i) : x_(plant_state(i, PlantState::kDisplacement));
    c[static_cast<int>(Channel::kVelocity)] = lti_ ? motion_(2 * i + 1) : x_(plant_state(i, PlantState::kVelocity));
    c[static_cast<int>(Channel::kAcceleration)] = logv_(3 * i);
    c[static_cast<int>(Channel::kMeasuredAcceleration)] = y_(measurement_index(i, LoopSignal::kMeasuredAcceleration));
    c[static_cast<int>(Channel::kDrive)] = u_applied_(i);
    c[static_cast<int>(Channel::kActuatorForce)] = logv_(3 * i + 1);
    c[static_cast<int>(Channel::kDeltaP)] = logv_(3 * i + 2);
  }
  if (points_.size() > 0) {
    if (!pt.outputs.empty())
      points_ = outputs_.tail(points_.size());
    else
      points_.noalias() = pt.C_points * x_;
    // the plant's feedthrough at t_k^-: the drive held just before (a black-box table's), or
    // none (the hydraulic plant's D is zero)
    if (lti_) points_.noalias() += pt.D_points * u_old_;
    for (Eigen::Index j = 0; j < points_.size(); ++j) row[static_cast<std::ptrdiff_t>(N) * kChannelsPerTable + j] = points_(j);
  }
  // 6. plant over one period, drive held
  if (!opt_.valve_flow_nonlinearity) {
    pt.step.apply(x_, u_applied_, &xt_);
    if (fractional_) {
      du_ = u_old_ - u_applied_;
      xt_.noalias() += pt.gamma_head * du_;
    }
    x_.swap(xt_);
  } else {
    const double h = T_ / opt_.rk4_substeps;
    for (int s = 0; s < opt_.rk4_substeps; ++s) {
      derivatives(pt, x_, u_applied_, &k1_);
      xt_ = x_ + 0.5 * h * k1_;
      derivatives(pt, xt_, u_applied_, &k2_);
      xt_ = x_ + 0.5 * h * k2_;
      derivatives(pt, xt_, u_applied_, &k3_);
      xt_ = x_ + h * k3_;
      derivatives(pt, xt_, u_applied_, &k4_);
      x_ += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
    }
  }
  return res;
}

namespace {
// The compensator's input selection P (inputs x loop signals) and output map G (tables x
// outputs): a drive output adds to its table's drive, a command output reaches the drives
// through TVC's reference gains K_ref (N x 3N).
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> realization_maps(const DiscreteRealization& dr, Eigen::Index n_signals,
                                                             int n_tables, const Eigen::MatrixXd& K_ref) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(dr.input_indices.size()), n_signals);
  for (std::size_t k = 0; k < dr.input_indices.size(); ++k)
    P(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(dr.input_indices[k])) = 1.0;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n_tables, static_cast<Eigen::Index>(dr.output_tables.size()));
  for (std::size_t j = 0; j < dr.output_tables.size(); ++j) {
    const int t = static_cast<int>(dr.output_tables[j]);
    const int port = dr.output_ports.empty() ? 0 : dr.output_ports[j];
    if (port == 0)
      G(t, static_cast<Eigen::Index>(j)) = 1.0;
    else
      G.col(static_cast<Eigen::Index>(j)) = K_ref.col(reference_index(t, port - 1));
  }
  return {P, G};
}

// The compensator's discrete transfer matrix Cd (zI - Ad)^-1 Bd + Dd at z.
Eigen::MatrixXcd discrete_response(const DiscreteRealization& dr, std::complex<double> z) {
  using cd = std::complex<double>;
  Eigen::MatrixXcd zA = -dr.Ad->cast<cd>();
  zA.diagonal().array() += z;
  return dr.Cd->cast<cd>() * zA.partialPivLu().solve(dr.Bd->cast<cd>()) + dr.Dd->cast<cd>();
}
}  // namespace

Eigen::MatrixXcd Simulator::digital_frf(double f_hz) const {
  if (lti_) return lti_digital_frf(f_hz);
  using cd = std::complex<double>;
  const int N = n_tables_;
  const double w = 2.0 * 3.14159265358979323846 * f_hz;
  const cd z = std::exp(cd(0.0, w * T_));
  const cd zd = std::pow(z, -opt_.delay_samples);
  // Solved on the balanced system (the same similarity as the continuous view).
  const Eigen::VectorXd& sc = balance_;
  const Eigen::MatrixXd Phi = sc.cwiseInverse().asDiagonal() * before_.step.phi() * sc.asDiagonal();
  const Eigen::MatrixXd Gam = sc.cwiseInverse().asDiagonal() * before_.step.gamma();
  const Eigen::MatrixXd Cm = C_meas_ * sc.asDiagonal(), Ca = C_log_ * sc.asDiagonal();
  // The compensator's discrete transfer matrix Kc(z) from its inputs (loop signals, a
  // linear function Sx x + Sr r of the state and the references) to the drive.
  Eigen::MatrixXcd fb = (K_fb_ * Cm).cast<cd>(), ff = K_ref_.cast<cd>();
  if (const DiscreteRealization dr = compensator_ ? compensator_->discrete_realization() : DiscreteRealization{};
      dr.Ad != nullptr) {
    const Eigen::Index nS = N * kLoopSignalsPerTable;
    const Eigen::MatrixXd Sx = S_meas_ * Cm;
    const Eigen::MatrixXd& Sr = S_ref_;
    const auto [P, G] = realization_maps(dr, nS, N, K_ref_);
    const Eigen::MatrixXcd GKP = G.cast<cd>() * discrete_response(dr, z) * P.cast<cd>();
    fb -= GKP * Sx.cast<cd>();
    ff += GKP * Sr.cast<cd>();
  }
  Eigen::MatrixXcd M = -Phi.cast<cd>() + zd * Gam.cast<cd>() * fb;
  M.diagonal().array() += z;
  Eigen::MatrixXcd R = Eigen::MatrixXcd::Zero(3 * N, N);
  const cd jw(0.0, w);
  for (int j = 0; j < N; ++j) {
    R(reference_index(j, 0), j) = 1.0;
    R(reference_index(j, 1), j) = 1.0 / jw;
    R(reference_index(j, 2), j) = 1.0 / (jw * jw);
  }
  const Eigen::MatrixXcd X = M.partialPivLu().solve(zd * Gam.cast<cd>() * ff * R);
  Eigen::MatrixXcd H(N, N);
  for (int i = 0; i < N; ++i) H.row(i) = Ca.row(3 * i).cast<cd>() * X;
  return H;
}

StateSpace Simulator::digital_loop() const {
  if (lti_) return lti_digital_loop();
  const int N = n_tables_;
  const Eigen::Index n = before_.step.phi().rows();
  const Eigen::Index d = opt_.delay_samples;
  const Eigen::MatrixXd& Phi = before_.step.phi();
  const Eigen::MatrixXd& Gam = before_.step.gamma();
  // The drive of this tick from the state: u = Fx x + Fc xc (references at zero).
  Eigen::MatrixXd Fx = -K_fb_ * C_meas_;
  Eigen::MatrixXd Fc(N, 0), Ac(0, 0), Bcx(0, n);
  if (const DiscreteRealization dr = compensator_ ? compensator_->discrete_realization() : DiscreteRealization{};
      dr.Ad != nullptr) {
    const auto [P, G] = realization_maps(dr, S_meas_.rows(), N, K_ref_);
    const Eigen::MatrixXd Sx = P * S_meas_ * C_meas_;  // compensator inputs from the state
    Fx += G * (*dr.Dd) * Sx;
    Fc = G * (*dr.Cd);
    Ac = *dr.Ad;
    Bcx = (*dr.Bd) * Sx;
  }
  const Eigen::Index nc = Ac.rows(), nz = n + nc + d * N;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nz, nz);
  // x' = Phi x + Gamma u_applied; xc' = Ac xc + Bc x; the delay line shifts by one.
  M.topLeftCorner(n, n) = Phi;
  M.block(n, 0, nc, n) = Bcx;
  M.block(n, n, nc, nc) = Ac;
  if (d == 0) {
    M.topLeftCorner(n, n) += Gam * Fx;
    M.block(0, n, n, nc) = Gam * Fc;
  } else {
    const Eigen::Index s0 = n + nc;  // slot k holds the drive of k + 1 ticks ago
    M.block(0, s0 + (d - 1) * N, n, N) = Gam;
    M.block(s0, 0, N, n) = Fx;
    M.block(s0, n, N, nc) = Fc;
    for (Eigen::Index k = 1; k < d; ++k) M.block(s0 + k * N, s0 + (k - 1) * N, N, N).setIdentity();
  }
  // A correction added to the drive of this tick: into the plant's input, or the delay line's first slot.
  Eigen::MatrixXd Bc = Eigen::MatrixXd::Zero(nz, N);
  if (d == 0)
    Bc.topRows(n) = Gam;
  else
    Bc.block(n + nc, 0, N, N).setIdentity();
  StateSpace sys;
  sys.A = M;
  sys.B = Bc;
  sys.C = Eigen::MatrixXd::Zero(N, nz);
  for (int i = 0; i < N; ++i)
    sys.C.row(i).head(n) = C_meas_.row(measurement_index(i, LoopSignal::kMeasuredAcceleration));
  sys.D = Eigen::MatrixXd::Zero(N, N);
  sys.states.resize(static_cast<std::size_t>(nz));
  for (int i = 0; i < N; ++i) {
    sys.inputs.push_back({"table" + std::to_string(i + 1) + ".drive_correction", "1"});
    sys.outputs.push_back({"table" + std::to_string(i + 1) + ".measured_acceleration", "m/s^2"});
  }
  return sys;
}


// A linear table model's digital loop: each table's drive delayed by input_delay_ whole
// ticks, then held phi T late within the tick (Gamma_head), and the measurements' feedthrough
// of the drive held just before the sample (u_old, one tick further back):
//   y = C_m x + D_m Z1 u,  Z1 = diag(z^{-D_i - 1}),  z x = Phi x + Gamma(z) u,
//   Gamma(z) e_i = z^{-D_i} (Gamma_i + (z^{-1} - 1) Gamma_head_i),
//   u = ff R - fb x - fbD Z1 u   (fb, ff the law and the compensator, on x and r; fbD on u_old).
Eigen::MatrixXcd Simulator::lti_digital_frf(double f_hz) const {
  using cd = std::complex<double>;
  const int N = n_tables_;
  const double w = 2.0 * 3.14159265358979323846 * f_hz;
  const cd z = std::exp(cd(0.0, w * T_));
  const Eigen::VectorXd& sc = balance_;
  const Eigen::MatrixXd Phi = sc.cwiseInverse().asDiagonal() * before_.step.phi() * sc.asDiagonal();
  const Eigen::MatrixXd Gam = sc.cwiseInverse().asDiagonal() * before_.step.gamma();
  const Eigen::MatrixXd Gh = sc.cwiseInverse().asDiagonal() * before_.gamma_head;
  const Eigen::MatrixXd Cm = C_meas_ * sc.asDiagonal(), Ca = C_log_ * sc.asDiagonal();
  Eigen::MatrixXcd fby = K_fb_.cast<cd>(), ff = K_ref_.cast<cd>();  // on y and r
  if (const DiscreteRealization dr = compensator_ ? compensator_->discrete_realization() : DiscreteRealization{};
      dr.Ad != nullptr) {
    const auto [P, G] = realization_maps(dr, N * kLoopSignalsPerTable, N, K_ref_);
    const Eigen::MatrixXcd GKP = G.cast<cd>() * discrete_response(dr, z) * P.cast<cd>();
    fby -= GKP * S_meas_.cast<cd>();
    ff += GKP * S_ref_.cast<cd>();
  }
  Eigen::MatrixXcd Gz(Phi.rows(), N), Z1 = Eigen::MatrixXcd::Zero(N, N);
  for (int i = 0; i < N; ++i) {
    const int d = input_delay_[static_cast<std::size_t>(i)];
    Gz.col(i) = std::pow(z, -d) * (Gam.col(i).cast<cd>() + (1.0 / z - 1.0) * Gh.col(i).cast<cd>());
    Z1(i, i) = std::pow(z, -d - 1);
  }
  Eigen::MatrixXcd Q = Eigen::MatrixXcd::Identity(N, N) + fby * before_.D_meas.cast<cd>() * Z1;
  Q = Q.partialPivLu().inverse();
  const Eigen::MatrixXcd fb = fby * Cm.cast<cd>();
  Eigen::MatrixXcd M = -Phi.cast<cd>() + Gz * Q * fb;
  M.diagonal().array() += z;
  const Eigen::MatrixXcd R = reference_generator_response(N, f_hz);
  const Eigen::MatrixXcd X = M.partialPivLu().solve(Gz * Q * ff * R);
  const Eigen::MatrixXcd U = Q * (ff * R - fb * X);  // the drives
  Eigen::MatrixXcd H(N, N);
  for (int i = 0; i < N; ++i)
    H.row(i) = Ca.row(3 * i).cast<cd>() * X + before_.D_log.row(3 * i).cast<cd>() * Z1 * U;
  return H;
}

// The same loop as a discrete state space, one tick a step: state [x; compensator; slots],
// slot k holding every table's drive of k + 1 ticks ago (k < max delay + 1).
StateSpace Simulator::lti_digital_loop() const {
  const int N = n_tables_;
  const Eigen::MatrixXd& Phi = before_.step.phi();
  const Eigen::MatrixXd& Gam = before_.step.gamma();
  const Eigen::MatrixXd& Gh = before_.gamma_head;
  const Eigen::Index n = Phi.rows();
  int most = 0;
  for (int d : input_delay_) most = std::max(most, d);
  const Eigen::Index L = most + 1;
  // u = Ky y + Fc xc; y = Cm x + Dm E w (E picks each table's u_old from the slots).
  Eigen::MatrixXd Ky = -K_fb_, Fc(N, 0), Ac(0, 0), By(0, S_meas_.cols());
  if (const DiscreteRealization dr = compensator_ ? compensator_->discrete_realization() : DiscreteRealization{};
      dr.Ad != nullptr) {
    const auto [P, G] = realization_maps(dr, S_meas_.rows(), N, K_ref_);
    Ky += G * (*dr.Dd) * P * S_meas_;
    Fc = G * (*dr.Cd);
    Ac = *dr.Ad;
    By = (*dr.Bd) * P * S_meas_;
  }
  const Eigen::Index nc = Ac.rows(), s0 = n + nc, nz = s0 + L * N;
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(C_meas_.rows(), nz);  // y over the state
  Y.leftCols(n) = C_meas_;
  for (int i = 0; i < N; ++i)
    Y.col(s0 + static_cast<Eigen::Index>(input_delay_[static_cast<std::size_t>(i)]) * N + i) += before_.D_meas.col(i);
  Eigen::MatrixXd U = Ky * Y;  // the drive of this tick over the state
  U.middleCols(n, nc) += Fc;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nz, nz);
  Eigen::MatrixXd Bc = Eigen::MatrixXd::Zero(nz, N);
  M.topLeftCorner(n, n) = Phi;
  for (int i = 0; i < N; ++i) {
    const Eigen::Index d = input_delay_[static_cast<std::size_t>(i)];
    const Eigen::VectorXd tail = Gam.col(i) - Gh.col(i);
    if (d == 0) {
      M.topRows(n) += tail * U.row(i);
      Bc.block(0, i, n, 1) += tail;
    } else {
      M.block(0, s0 + (d - 1) * N + i, n, 1) += tail;
    }
    M.block(0, s0 + d * N + i, n, 1) += Gh.col(i);
  }
  M.middleRows(n, nc) = By * Y;
  M.block(n, n, nc, nc) += Ac;
  M.middleRows(s0, N) = U;
  Bc.block(s0, 0, N, N).setIdentity();
  for (Eigen::Index k = 1; k < L; ++k) M.block(s0 + k * N, s0 + (k - 1) * N, N, N).setIdentity();
  StateSpace sys;
  sys.A = M;
  sys.B = Bc;
  sys.C = Eigen::MatrixXd::Zero(N, nz);
  for (int i = 0; i < N; ++i) sys.C.row(i) = Y.row(measurement_index(i, LoopSignal::kMeasuredAcceleration));
  sys.D = Eigen::MatrixXd::Zero(N, N);
  sys.states.resize(static_cast<std::size_t>(nz));
  for (int i = 0; i < N; ++i) {
    sys.inputs.push_back({"table" + std::to_string(i + 1) + ".drive_correction", "1"});
    sys.outputs.push_back({"table" + std::to_string(i + 1) + ".measured_acceleration", "m/s^2"});
  }
  return sys;
}

Eigen::VectorXcd Simulator::digital_loop_poles() const {
  StateSpace sys = digital_loop();
  sys.B.resize(sys.A.rows(), 0);
  sys.C.resize(0, sys.A.rows());
  sys.D.resize(0, 0);
  sys.inputs.clear();
  sys.outputs.clear();
  return poles(sys);
}

void Simulator::require_digital_stable() const {
  const Eigen::VectorXcd z = digital_loop_poles();
  std::string list;
  int bad = 0;
  const bool integrators = lti_ && params_.lti->command == TableCommand::kAcceleration;
  for (const auto& p : z) {
    if (std::abs(p) < 1.0 - 1e-9) continue;
    if (integrators && std::abs(p - 1.0) < 1e-6) continue;  // the model's own integrators (lti_table.hpp)
    ++bad;
    if (p.imag() < 0.0 || bad > 6) continue;  // a conjugate pair once; the first few
    char buf[96];
    if (!std::isfinite(std::abs(p)))
      std::snprintf(buf, sizeof buf, "a non-finite pole");
    else
      std::snprintf(buf, sizeof buf, "|z| = %.5g at %.4g Hz", std::abs(p),
                    std::abs(std::arg(p)) * opt_.sample_rate_hz / (2.0 * 3.14159265358979323846));
    list += (list.empty() ? "" : ", ") + std::string(buf);
  }
  if (bad == 0) return;
  char head[160];
  std::snprintf(head, sizeof head,
                "unstable digital loop at %g Hz with a %d-sample delay: %d pole(s) on or outside the unit circle: ",
                opt_.sample_rate_hz, opt_.delay_samples, bad);
  throw UnstableLoopError(head + list);
}

RunReport Simulator::run(std::span<const Reference> refs, TimeHistory* log) {
  if (!log) {
    DiscardSink none;  // no log wanted: the report alone
    return run(refs, none);
  }
  TimeHistorySink sink(log);
  return run(refs, sink);
}

RunReport Simulator::run(std::span<const Reference> refs, RunSink& sink) {
  for (const Reference& r : refs)
    if (r.velocity_m_s.size() != r.size() || r.displacement_m.size() != r.size())
      throw std::invalid_argument("simulate: a reference's acceleration, velocity and displacement differ in length");
  std::vector<ReferenceView> views(refs.begin(), refs.end());
  std::vector<ReferenceSource*> sources;
  for (ReferenceView& v : views) sources.push_back(&v);
  return run(std::span<ReferenceSource* const>(sources), sink);
}

RunReport Simulator::run(std::span<ReferenceSource* const> refs, RunSink& sink) {
  const int N = n_tables_;
  if (refs.size() != 1 && refs.size() != static_cast<std::size_t>(N))
    throw std::invalid_argument("simulate: " + std::to_string(refs.size()) + " references for " + std::to_string(N) +
                                " tables");
  const std::size_t K = refs[0]->size();
  for (ReferenceSource* r : refs) {
    if (std::abs(r->fs_hz() - opt_.sample_rate_hz) > 1e-9 * opt_.sample_rate_hz)
      throw std::invalid_argument("simulate: reference at " + std::to_string(r->fs_hz()) + " Hz for a loop at " +
                                  std::to_string(opt_.sample_rate_hz) + " Hz");
    if (r->size() != K) throw std::invalid_argument("simulate: references differ in length");
    r->rewind();
  }
  const bool shared = refs.size() == 1;
  sink.begin(channels_, opt_.sample_rate_hz, N, K);

  reset();
  RunReport rep;
  const double max_disp = opt_.stroke_limit ? opt_.stroke_m : 100.0;
  const std::size_t width = channels_.size();
  std::size_t in_block = 0;
  for (std::size_t k = 0; k < K; ++k) {
    if (in_block == 0) {
      const std::size_t m = std::min(kBlockRows, K - k);
      for (std::size_t s = 0; s < refs.size(); ++s)
        refs[s]->read(m, ref_a_.data() + s * kBlockRows, ref_v_.data() + s * kBlockRows,
                      ref_d_.data() + s * kBlockRows);
    }
    const TickResult t = tick(k, in_block, shared, block_.data() + in_block * width);
    rep.samples = k + 1;
    if (++in_block == kBlockRows) {
      sink.write(block_.data(), in_block);
      in_block = 0;
    }
    if (t.saturated) ++rep.saturated_samples;
    if (stop_ != Stop::kNone && static_cast<long long>(k) >= end_tick_) {
      rep.status = RunStatus::kInterlock;
      rep.stopped_at_s = static_cast<double>(k + 1) * T_;
      break;
    }
    // 7. checks on the state at t_{k+1}
    const bool finite = x_.allFinite();
    int beyond = -1;
    if (lti_) motion_.noalias() = pt_now().C_motion * x_;
    const auto displacement = [&](int i) { return lti_ ? motion_(2 * i) : x_(plant_state(i, PlantState::kDisplacement)); };
    for (int i = 0; i < N && beyond < 0; ++i)
      if (!(std::abs(displacement(i)) <= max_disp)) beyond = i;
    if (finite && beyond < 0) continue;
    rep.stopped_at_s = static_cast<double>(k + 1) * T_;
    char buf[256];
    if (!finite || !opt_.stroke_limit) {
      rep.status = RunStatus::kDiverged;
      std::snprintf(buf, sizeof buf, "diverged at t = %.4f s: %s", rep.stopped_at_s,
                    finite ? "a table moved beyond 100 m" : "the state is no longer finite");
    } else {
      rep.status = RunStatus::kInterlock;
      std::snprintf(buf, sizeof buf, "interlock tripped at t = %.4f s: table %d at %.4g m, beyond its stroke of %.4g m",
                    rep.stopped_at_s, beyond + 1, displacement(beyond), opt_.stroke_m);
    }
    rep.message = buf;
    break;
  }
  if (in_block > 0) sink.write(block_.data(), in_block);
  sink.end();
  rep.events = describe_events(rep.samples);
  if (stop_ != Stop::kNone && rep.message.empty()) {
    // the stop that ended the run: the first trip whose action stops
    for (const SafetyEvent& e : rep.events)
      if (e.kind == SafetyEvent::Kind::kInterlock && e.detail != "indicate") {
        char buf[128];
        std::snprintf(buf, sizeof buf, "; the drive was zero from t = %.4f s and the run ended at t = %.4f s",
                      static_cast<double>(zero_tick_) * T_, rep.stopped_at_s);
        rep.message = e.describe() + buf;
        break;
      }
  }
  if (rep.status == RunStatus::kOk && rep.saturated_samples > 0) rep.status = RunStatus::kSaturated;
  return rep;
}

}  // namespace shakearray
