#include "shakearray/compensators/framework/fallback.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "shakearray/core/loop_signals.hpp"

namespace shakearray {

GuardLimits guard_limits(const ModelParams& model, const SimulationOptions& o) {
  const double T = 1.0 / o.sample_rate_hz;
  GuardLimits g;
  for (const TableParams& t : model.tables) {
    const double a_fs = o.adc_range_acceleration_m_s2, v_fs = o.adc_range_velocity_m_s;
    const double dp = 2.0 * (4.0 * t.bulk_modulus_pa / t.oil_volume_m3) *
                      (2.0 * t.flow_gain_m3_per_s + t.piston_area_m2 * v_fs +
                       t.total_flow_pressure_coefficient() * o.supply_pressure_pa) *
                      T;
    // kMeasuredSignals order: displacement, velocity, acceleration, delta_p, force
    const double range[] = {o.adc_range_displacement_m, v_fs, a_fs, o.supply_pressure_pa,
                            t.piston_area_m2 * o.supply_pressure_pa};
    const double jump[] = {2.0 * v_fs * T, 2.0 * a_fs * T, o.safety.fallback.acceleration_slew_m_s3 * T, dp,
                           t.piston_area_m2 * dp};
    g.range.insert(g.range.end(), std::begin(range), std::end(range));
    g.jump.insert(g.jump.end(), std::begin(jump), std::end(jump));
    g.mass.push_back(t.mass_kg);
    g.area.push_back(t.piston_area_m2);
  }
  // The specimen's force on each table: rows n + b of K and C at its attachments b.
  const Specimen& sp = model.specimen;
  std::vector<double> k_sum(model.tables.size(), 0.0), c_sum(model.tables.size(), 0.0);
  const Eigen::Index n = sp.interior_dofs();
  for (int b = 0; b < sp.boundary_dofs(); ++b) {
    const auto tb = static_cast<std::size_t>(sp.attachment_tables[static_cast<std::size_t>(b)]);
    k_sum[tb] += sp.stiffness_n_per_m.row(n + b).cwiseAbs().sum();
    c_sum[tb] += sp.damping_n_s_per_m.row(n + b).cwiseAbs().sum();
  }
  for (std::size_t i = 0; i < model.tables.size(); ++i)
    g.force_jump.push_back(2.0 * T * (k_sum[i] * o.adc_range_velocity_m_s + c_sum[i] * o.adc_range_acceleration_m_s2) +
                           model.tables[i].mass_kg * 0.5);
  return g;
}

GuardedCompensator::GuardedCompensator(std::unique_ptr<Compensator> inner, const FallbackRule& rule, GuardLimits limits,
                                       int n_tables, double fs)
    : inner_(std::move(inner)), rule_(rule), n_tables_(n_tables), T_(1.0 / fs) {
  if (!inner_) throw std::invalid_argument("GuardedCompensator: no compensator to guard");
  rule_.validate(fs);
  const auto per = static_cast<std::size_t>(kMeasurementsPerTable) * static_cast<std::size_t>(n_tables);
  const auto tables = static_cast<std::size_t>(n_tables);
  if (limits.range.size() != per || limits.jump.size() != per || limits.force_jump.size() != tables ||
      limits.mass.size() != tables || limits.area.size() != tables)
    throw std::invalid_argument("GuardedCompensator: limits for another number of tables");
  frozen_ticks_ = std::max(2LL, std::llround(rule_.frozen_s * fs));
  ramp_ticks_ = std::llround(rule_.ramp_s * fs);
  window_ = static_cast<int>(std::max(2LL, std::llround(rule_.window_s * fs)));
  const std::vector<std::string> req = inner_->required_signals();
  auto reads = [&](LoopSignal s) {
    return std::find(req.begin(), req.end(), std::string(loop_signal_name(s))) != req.end();
  };
  for (int i = 0; i < n_tables; ++i)
    for (int m = 0; m < kMeasurementsPerTable; ++m) {
      const LoopSignal s = kMeasuredSignals[m];
      if (!reads(s)) continue;
      const std::size_t at = static_cast<std::size_t>(i * kMeasurementsPerTable + m);
      watched_.push_back({i, s, limits.range[at], limits.jump[at], 0.0, 0});
      if (s == LoopSignal::kMeasuredAcceleration || s == LoopSignal::kMeasuredVelocity) check_consistency_ = true;
    }
  if (reads(LoopSignal::kMeasuredAcceleration) &&
      (reads(LoopSignal::kMeasuredDeltaP) || reads(LoopSignal::kMeasuredForce)))
    for (int i = 0; i < n_tables; ++i) {
      const auto ti = static_cast<std::size_t>(i);
      forces_.push_back(
          {i, !reads(LoopSignal::kMeasuredDeltaP), limits.mass[ti], limits.area[ti], limits.force_jump[ti], 0.0});
    }
  const auto n = static_cast<std::size_t>(n_tables);
  const auto w = static_cast<std::size_t>(window_);
  ref_last_.assign(n, 0.0);
  ref_moving_.assign(n, 0);
  vel_ring_.assign(n * (w + 1), 0.0);
  trap_ring_.assign(n * w, 0.0);
  abs_ring_.assign(n * w, 0.0);
  trap_sum_.assign(n, 0.0);
  abs_sum_.assign(n, 0.0);
  acc_last_.assign(n, 0.0);
  held_.assign(n, 0.0);
  held_command_.assign(n * kCommandPerTable, 0.0);
  command_scratch_.assign(n * kCommandPerTable, 0.0);
}

void GuardedCompensator::reset() noexcept {
  inner_->reset();
  for (Watched& w : watched_) {
    w.last = 0.0;
    w.unchanged = 0;
  }
  for (ForceWatch& f : forces_) f.last = 0.0;
  std::fill(ref_last_.begin(), ref_last_.end(), 0.0);
  std::fill(ref_moving_.begin(), ref_moving_.end(), 0);
  for (auto* v : {&vel_ring_, &trap_ring_, &abs_ring_, &trap_sum_, &abs_sum_, &acc_last_, &held_, &held_command_})
    std::fill(v->begin(), v->end(), 0.0);
  tick_ = 0;
  slot_ = vslot_ = 0;
  detected_ = false;
}

void GuardedCompensator::detect(int table, LoopSignal s, const char* rule, double value, double limit,
                                double t) noexcept {
  if (detected_) return;
  detected_ = true;
  detected_tick_ = tick_;
  detected_t_ = t;
  detected_table_ = table + 1;
  detected_signal_ = s;
  detected_rule_ = rule;
  detected_value_ = value;
  detected_limit_ = limit;
}

void GuardedCompensator::check_consistency(const LoopSignals& in) noexcept {
  const auto w = static_cast<std::size_t>(window_);
  // slot_ = tick mod W and vslot_ = tick mod (W + 1), kept as counters (no division a tick)
  const std::size_t slot = slot_, vslot = vslot_;
  slot_ = slot_ + 1 == w ? 0 : slot_ + 1;
  vslot_ = vslot_ == w ? 0 : vslot_ + 1;
  const bool resum = slot == 0;  // the running sums summed again once a window, against rounding
  for (int i = 0; i < n_tables_; ++i) {
    const auto ti = static_cast<std::size_t>(i);
    const double a = in.get(i, LoopSignal::kMeasuredAcceleration), v = in.get(i, LoopSignal::kMeasuredVelocity);
    double* trap = trap_ring_.data() + ti * w;
    double* ab = abs_ring_.data() + ti * w;
    double* vel = vel_ring_.data() + ti * (w + 1);
    const double tr = tick_ == 0 ? 0.0 : 0.5 * T_ * (a + acc_last_[ti]);
    trap_sum_[ti] += tr - trap[slot];
    abs_sum_[ti] += T_ * std::abs(a) - ab[slot];
    trap[slot] = tr;
    ab[slot] = T_ * std::abs(a);
    vel[vslot] = v;
    acc_last_[ti] = a;
    if (resum) {
      double s1 = 0.0, s2 = 0.0;
      for (std::size_t j = 0; j < w; ++j) {
        s1 += trap[j];
        s2 += ab[j];
      }
      trap_sum_[ti] = s1;
      abs_sum_[ti] = s2;
    }
    if (tick_ < window_) continue;  // a full window first
    const double v_old = vel[vslot == w ? 0 : vslot + 1];
    const double r = (v - v_old) - trap_sum_[ti];
    const double limit = rule_.consistency_m_s + rule_.consistency_rel * abs_sum_[ti];
    if (!(std::abs(r) <= limit))
      detect(i, LoopSignal::kMeasuredAcceleration, "inconsistent with the velocity", r, limit, in.t_s);
  }
}

void GuardedCompensator::step(const LoopSignals& in, std::span<double> drive) noexcept {
  step_with_command(in, command_scratch_, drive);
}

void GuardedCompensator::step_with_command(const LoopSignals& in, std::span<double> command,
                                           std::span<double> drive) noexcept {
  if (!detected_) {
    for (int i = 0; i < n_tables_; ++i) {
      const auto ti = static_cast<std::size_t>(i);
      const double ra = in.get(i, LoopSignal::kReferenceAcceleration);
      ref_moving_[ti] = (tick_ > 0 && ra != ref_last_[ti]) ? ref_moving_[ti] + 1 : 0;
      ref_last_[ti] = ra;
    }
    for (Watched& w : watched_) {
      const double y = in.get(w.table, w.signal);
      if (!std::isfinite(y) || std::abs(y) >= 0.99 * w.range) {
        detect(w.table, w.signal, "beyond its full scale", y, w.range, in.t_s);
        break;
      }
      if (tick_ > 0 && std::abs(y - w.last) > w.jump) {
        detect(w.table, w.signal, "jumped", y - w.last, w.jump, in.t_s);
        break;
      }
      w.unchanged = (tick_ > 0 && y == w.last) ? w.unchanged + 1 : 0;
      w.last = y;
      if (w.unchanged >= frozen_ticks_ && ref_moving_[static_cast<std::size_t>(w.table)] >= frozen_ticks_) {
        detect(w.table, w.signal, "frozen", y, static_cast<double>(frozen_ticks_) * T_, in.t_s);
        break;
      }
    }
    for (ForceWatch& f : forces_) {
      if (detected_) break;
      const double a = in.get(f.table, LoopSignal::kMeasuredAcceleration);
      const double F = f.mass * a - (f.load_cell ? in.get(f.table, LoopSignal::kMeasuredForce)
                                                 : f.area * in.get(f.table, LoopSignal::kMeasuredDeltaP));
      if (tick_ > 0 && !(std::abs(F - f.last) <= f.jump))
        detect(f.table, f.load_cell ? LoopSignal::kMeasuredForce : LoopSignal::kMeasuredDeltaP,
               "moved the interaction force faster than the specimen can", F - f.last, f.jump, in.t_s);
      f.last = F;
    }
    if (!detected_ && check_consistency_) check_consistency(in);
  }
  if (!detected_) {
    ++tick_;
    inner_->step_with_command(in, command, drive);
    std::copy(drive.begin(), drive.end(), held_.begin());
    std::copy(command.begin(), command.end(), held_command_.begin());
    return;
  }
  // Fallen back: the compensator is no longer fed; its last correction is ramped out.
  const long long since = tick_ - detected_tick_;
  ++tick_;
  const double g =
      since >= ramp_ticks_ ? 0.0 : 1.0 - static_cast<double>(since + 1) / static_cast<double>(ramp_ticks_ + 1);
  for (std::size_t i = 0; i < drive.size(); ++i) drive[i] = g * held_[i];
  for (std::size_t i = 0; i < command.size(); ++i) command[i] = g * held_command_[i];
}

Compensator* unguarded(Compensator* c) noexcept {
  auto* g = dynamic_cast<GuardedCompensator*>(c);
  return g ? &g->inner() : c;
}
const Compensator* unguarded(const Compensator* c) noexcept {
  const auto* g = dynamic_cast<const GuardedCompensator*>(c);
  return g ? &g->inner() : c;
}

std::vector<CompensatorEvent> GuardedCompensator::events() const {
  if (!detected_) return {};
  CompensatorEvent e;
  e.t_s = detected_t_;
  e.table = detected_table_;
  e.signal = std::string(loop_signal_name(detected_signal_));
  e.rule = detected_rule_;
  e.value = detected_value_;
  e.limit = detected_limit_;
  return {e};
}

}  // namespace shakearray
