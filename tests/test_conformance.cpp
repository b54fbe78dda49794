// The conformance suite (experiments/runs/conformance.hpp) over every registered compensator,
// and on compensators built to break each rule, so that each check is seen to fail.
#include <gtest/gtest.h>

#include "shakearray/experiments/runs/alloc_counter.hpp"
#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/experiments/runs/conformance.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace shakearray {
namespace {

ConformanceOptions with_counter() {
  ConformanceOptions o;
  o.count_allocations = [](const std::function<void()>& f) { return allocations_during(f); };
  return o;
}

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST_P(Conformance, EveryRuleHoldsForOneTwoAndThreeTables) {
  const ConformanceReport r = check_conformance(registry(), GetParam(), with_counter());
  EXPECT_EQ(r.checks.size(), 21u);  // seven checks, three table counts
  for (const ConformanceCheck& c : r.checks) {
    EXPECT_TRUE(c.passed || c.skipped) << r.text();
    if (c.name == "no allocation") {
      EXPECT_FALSE(c.skipped) << r.text();
    }
  }
}

std::vector<std::string> registered() {
  std::vector<std::string> names;
  for (const auto& e : registry().entries()) names.push_back(e.name);
  return names;
}
INSTANTIATE_TEST_SUITE_P(EveryRegisteredCompensator, Conformance, ::testing::ValuesIn(registered()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// The variations on purpose: each breaks one rule.
struct Flaw {
  bool allocate = false, keep_state = false, wrong_realization = false, undeclared_read = false;
};
struct FlawedParams {
  double gain = 1.0;
  static const ParamTable<FlawedParams>& table() {
    static const ParamTable<FlawedParams> t{number("gain", &FlawedParams::gain, "1", Range::any(), "gain")};
    return t;
  }
};

class Flawed final : public LtiCompensator {
 public:
  Flawed(const ModelParams& m, double fs, double gain, Flaw f)
      : LtiCompensator(lowpass(m, gain), fs), flaw_(f), wrong_(lowpass(m, 1.5 * gain)) {}
  std::string_view name() const noexcept override { return "flawed"; }
  void reset() noexcept override {
    if (!flaw_.keep_state) LtiCompensator::reset();
  }
  void step(const LoopSignals& in, std::span<double> out) noexcept override {
    if (flaw_.allocate) scratch_.push_back(1.0);
    LtiCompensator::step(in, out);
    if (flaw_.undeclared_read)  // the force, which required_signals() does not name
      for (int i = 0; i < in.n_tables; ++i) out[static_cast<std::size_t>(i)] += 1e-9 * in.get(i, LoopSignal::kMeasuredForce);
  }
  const StateSpace* realization() const noexcept override {
    return flaw_.wrong_realization ? &wrong_ : LtiCompensator::realization();
  }

 private:
  // 0.01 * gain * 10 Hz low pass of each table's measured acceleration.
  static StateSpace lowpass(const ModelParams& m, double gain) {
    std::vector<StateSpace> parts;
    for (int i = 0; i < m.n_tables(); ++i) {
      const std::string tn = "table" + std::to_string(i + 1);
      parts.push_back(named(first_order(0.0, 0.01 * gain * 62.8, 62.8), {{tn + ".measured_acceleration", "m/s^2"}},
                            {{tn + ".drive_correction", "1"}}));
    }
    return append(parts);
  }
  Flaw flaw_;
  StateSpace wrong_;
  std::vector<double> scratch_;
};

ConformanceReport check_flawed(Flaw flaw) {
  CompensatorRegistry r;
  r.add(compensator_entry<FlawedParams>("flawed", "breaks a rule", FlawedParams::table(),
                                        [flaw](const FlawedParams& p, const CompensatorContext& ctx) {
                                          return std::make_unique<Flawed>(*ctx.model, ctx.sample_rate_hz, p.gain, flaw);
                                        }));
  return check_conformance(r, "flawed", with_counter());
}

bool check_failed(const ConformanceReport& r, const std::string& name) {
  for (const auto& c : r.checks)
    if (c.name == name && !c.passed && !c.skipped) return true;
  return false;
}

TEST(ConformanceSuite, PassesASoundCompensatorAndFailsEachFlaw) {
  EXPECT_TRUE(check_flawed({}).passed()) << check_flawed({}).text();
  const ConformanceReport alloc = check_flawed({.allocate = true});
  EXPECT_TRUE(check_failed(alloc, "no allocation")) << alloc.text();
  const ConformanceReport state = check_flawed({.keep_state = true});
  EXPECT_TRUE(check_failed(state, "reset")) << state.text();
  const ConformanceReport views = check_flawed({.wrong_realization = true});
  EXPECT_TRUE(check_failed(views, "views agree")) << views.text();
  EXPECT_FALSE(check_failed(views, "reset"));
  const ConformanceReport undeclared = check_flawed({.undeclared_read = true});
  EXPECT_TRUE(check_failed(undeclared, "declared signals")) << undeclared.text();
  EXPECT_FALSE(check_failed(undeclared, "reset"));
  EXPECT_FALSE(check_failed(check_flawed({}), "declared signals"));
}

TEST(ConformanceSuite, AnUnknownNameFailsToBuildNamingTheKnownOnes) {
  const ConformanceReport r = check_conformance(registry(), "nonesuch");
  ASSERT_FALSE(r.passed());
  EXPECT_NE(r.checks[0].detail.find("unknown compensator 'nonesuch' (known: none, ffc"), std::string::npos) << r.text();
}

}  // namespace
}  // namespace shakearray
