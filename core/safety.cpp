#include "shakearray/core/safety.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "shakearray/core/loop_signals.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {

constexpr std::string_view kSignalNames[] = {"stroke",  "velocity", "acceleration",  "force",
                                             "delta_p", "drive",    "tracking_error"};
constexpr std::string_view kSignalUnits[] = {"m", "m/s", "m/s^2", "N", "Pa", "1", "m"};
constexpr std::string_view kActionNames[] = {"indicate", "controlled_stop", "immediate_stop"};
constexpr std::string_view kFaultNames[] = {"dropout", "stuck", "spikes", "drift", "gain", "noise"};
constexpr std::string_view kSensorNames[] = {"displacement", "velocity", "acceleration", "delta_p", "force"};

template <std::size_t N>
std::size_t parse_name(const std::string& text, const std::string_view (&names)[N], const std::string& where,
                       const char* what) {
  for (std::size_t i = 0; i < N; ++i)
    if (names[i] == text) return i;
  std::string known;
  for (auto n : names) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument(where + " = \"" + text + "\" is not a known " + what + " (known: " + known + ")");
}

}  // namespace

std::string_view to_string(InterlockSignal s) noexcept { return kSignalNames[static_cast<int>(s)]; }
std::string_view unit_of(InterlockSignal s) noexcept { return kSignalUnits[static_cast<int>(s)]; }
std::string_view to_string(InterlockAction a) noexcept { return kActionNames[static_cast<int>(a)]; }
std::string_view to_string(FaultType t) noexcept { return kFaultNames[static_cast<int>(t)]; }

InterlockSignal parse_interlock_signal(const std::string& text, const std::string& where) {
  return static_cast<InterlockSignal>(parse_name(text, kSignalNames, where, "interlock signal"));
}
InterlockAction parse_interlock_action(const std::string& text, const std::string& where) {
  return static_cast<InterlockAction>(parse_name(text, kActionNames, where, "interlock action"));
}
FaultType parse_fault_type(const std::string& text, const std::string& where) {
  return static_cast<FaultType>(parse_name(text, kFaultNames, where, "fault type"));
}
LoopSignal parse_fault_sensor(const std::string& text, const std::string& where) {
  return kMeasuredSignals[parse_name(text, kSensorNames, where, "sensor")];
}
std::string_view sensor_name(LoopSignal measured) noexcept {
  for (int k = 0; k < kMeasurementsPerTable; ++k)
    if (kMeasuredSignals[k] == measured) return kSensorNames[k];
  return "?";
}

std::string_view to_string(SafetyEvent::Kind k) noexcept {
  switch (k) {
    case SafetyEvent::Kind::kInterlock:
      return "interlock";
    case SafetyEvent::Kind::kFallback:
      return "fallback";
    case SafetyEvent::Kind::kFault:
      return "fault";
  }
  return "?";
}

const ParamTable<FallbackRule>& FallbackRule::table() {
  using F = FallbackRule;
  static const ParamTable<F> t{
      flag("fallback", &F::enabled, "every compensator inside the fallback"),
      number("fallback_ramp_s", &F::ramp_s, "s", Range::at_least(0.0), "the correction ramped out over this"),
      number("fallback_frozen_s", &F::frozen_s, "s", Range::above(0.0),
             "a reading unchanged this long while the reference moves"),
      number("fallback_window_s", &F::window_s, "s", Range::above(0.0), "acceleration-velocity consistency window"),
      number("fallback_consistency_m_s", &F::consistency_m_s, "m/s", Range::above(0.0), "its absolute tolerance"),
      number("fallback_consistency_rel", &F::consistency_rel, "1", Range::half_open(0.0, 1.0),
             "and relative, of the window's integral of |a|"),
      number("fallback_acceleration_slew_m_s3", &F::acceleration_slew_m_s3, "m/s^3", Range::above(0.0),
             "the largest plausible change of a_m per second"),
  };
  return t;
}

void FallbackRule::validate(double fs) const {
  const std::string w = "safety";
  check_params(table(), *this, w);
  if (window_s * fs < 2.0 || window_s > 1.0)
    check::fail(w, "fallback_window_s", window_s, "must span at least 2 ticks and at most 1 s");
  if (frozen_s * fs < 2.0) check::fail(w, "fallback_frozen_s", frozen_s, "must span at least 2 ticks");
}

const ParamTable<SafetyOptions>& SafetyOptions::table() {
  using S = SafetyOptions;
  static const ParamTable<S> t{
      number("stop_ramp_s", &S::stop_ramp_s, "s", Range::at_least(0.0), "controlled stop: the drive ramped to zero"),
      number("after_stop_s", &S::after_stop_s, "s", Range::at_least(0.0), "logged after the drive reaches zero"),
  };
  return t;
}

void SafetyOptions::validate(int n_tables) const {
  check_params(table(), *this, "safety");
  for (const InterlockLimit& l : interlocks) {
    const std::string w = "interlock." + l.name;
    check::positive(w, "limit", l.limit);
    if (l.table < 0 || l.table > n_tables)
      check::fail(w, "table", l.table, "must be in [0, " + std::to_string(n_tables) + "] (0 = every table)");
  }
  for (const SensorFault& f : faults) {
    const std::string w = "fault." + f.name;
    if (f.table < 1 || f.table > n_tables)
      check::fail(w, "table", f.table, "must be in [1, " + std::to_string(n_tables) + "]");
    check::non_negative(w, "onset_s", f.onset_s);
    check::non_negative(w, "duration_s", f.duration_s);
    check::finite(w, "value", f.value);
    check::non_negative(w, "amplitude", f.amplitude);
    check::finite(w, "rate", f.rate);
    check::non_negative(w, "spike_rate_hz", f.spike_rate_hz);
    if ((f.type == FaultType::kSpikes || f.type == FaultType::kNoise) && !(f.amplitude > 0.0))
      check::fail(w, "amplitude", f.amplitude,
                  std::string("must be > 0 for a ") + std::string(to_string(f.type)) + " fault");
    if (f.type == FaultType::kSpikes && !(f.spike_rate_hz > 0.0))
      check::fail(w, "spike_rate_hz", f.spike_rate_hz, "must be > 0 for a spikes fault");
    if ((f.type == FaultType::kDrift || f.type == FaultType::kGain) && f.rate == 0.0)
      check::fail(w, "rate", f.rate, std::string("must not be 0 for a ") + std::string(to_string(f.type)) + " fault");
  }
}

std::string SafetyEvent::describe() const {
  char buf[384];
  switch (kind) {
    case Kind::kInterlock:
      std::snprintf(buf, sizeof buf, "interlock '%s' tripped at t = %.4f s: table %d %s %.4g > %.4g; %s", name.c_str(),
                    t_s, table, signal.c_str(), value, limit, detail.c_str());
      break;
    case Kind::kFallback:
      std::snprintf(buf, sizeof buf, "compensator '%s' fell back at t = %.4f s: table %d %s %s (%.4g, limit %.4g)",
                    name.c_str(), t_s, table, signal.c_str(), detail.c_str(), value, limit);
      break;
    case Kind::kFault:
      std::snprintf(buf, sizeof buf, "fault '%s' (%s) began at t = %.4f s on table %d %s", name.c_str(), detail.c_str(),
                    t_s, table, signal.c_str());
      break;
  }
  return buf;
}

FaultInjector::FaultInjector(std::span<const SensorFault> faults, int n_tables, double sample_rate_hz)
    : T_(1.0 / sample_rate_hz) {
  // delta_p faults first (the force is derived from their reading again), then the rest.
  for (int pass = 0; pass < 2; ++pass)
    for (const SensorFault& f : faults) {
      if ((f.sensor == LoopSignal::kMeasuredForce) != (pass == 1)) continue;
      if (f.table < 1 || f.table > n_tables) throw std::invalid_argument("fault." + f.name + ".table is out of range");
      State s;
      s.f = f;
      s.onset = std::llround(f.onset_s * sample_rate_hz);
      s.end = f.duration_s > 0.0 ? s.onset + std::max(1LL, std::llround(f.duration_s * sample_rate_hz)) : -1;
      s.index = measurement_index(f.table - 1, f.sensor);
      faults_.push_back(std::move(s));
    }
  began_.assign(faults_.size(), -1);
  reset();
}

void FaultInjector::schedule_spike(State& s, long long from) noexcept {
  std::exponential_distribution<double> gap(s.f.spike_rate_hz);
  s.next_spike = from + std::max(1LL, std::llround(gap(s.rng) / T_));
}

void FaultInjector::reset() noexcept {
  for (State& s : faults_) {
    s.rng.seed(s.f.seed);
    s.normal.reset();
    s.held = s.last = 0.0;
    if (s.f.type == FaultType::kSpikes) schedule_spike(s, s.onset - 1);
  }
  for (auto& b : began_) b = -1;
}

void FaultInjector::apply(std::size_t tick, Eigen::Ref<Eigen::VectorXd> m,
                          std::span<const double> piston_area) noexcept {
  const auto k = static_cast<long long>(tick);
  for (std::size_t n = 0; n < faults_.size(); ++n) {
    State& s = faults_[n];
    double& y = m(s.index);
    if (k < s.onset || (s.end >= 0 && k >= s.end)) {
      if (k < s.onset) s.last = y;
      continue;
    }
    if (began_[n] < 0) {
      began_[n] = k;
      s.held = s.last;
    }
    const double since = static_cast<double>(k - s.onset) * T_;
    switch (s.f.type) {
      case FaultType::kDropout:
        y = s.f.zero ? 0.0 : s.held;
        break;
      case FaultType::kStuck:
        y = s.f.value;
        break;
      case FaultType::kSpikes:
        if (k >= s.next_spike) {
          y += (s.rng() & 1U) ? s.f.amplitude : -s.f.amplitude;
          schedule_spike(s, k);
        }
        break;
      case FaultType::kDrift:
        y += s.f.rate * since;
        break;
      case FaultType::kGain:
        y *= 1.0 + s.f.rate * since;
        break;
      case FaultType::kNoise:
        y += s.f.amplitude * s.normal(s.rng);
        break;
    }
    if (s.f.sensor == LoopSignal::kMeasuredDeltaP) {
      const int t = s.f.table - 1;
      m(measurement_index(t, LoopSignal::kMeasuredForce)) = piston_area[static_cast<std::size_t>(t)] * y;
    }
  }
}

}  // namespace shakearray
