// The plant changing during a run (Simulator::change_plant_at, simulate.change), and the
// online identification that keeps FFC's inverse current (compensators/adaptive_ffc.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/run.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;
using testing::sine_reference;

std::vector<double> run_acc(const ModelParams& m, double change_at, const ModelParams* after, std::size_t n) {
  Simulator sim(m, SimulationOptions{});
  if (after) sim.change_plant_at(change_at, *after);
  const Reference r = sine_reference(9.0, 4096.0, n, 0.5);
  TimeHistory log;
  (void)sim.run(std::span<const Reference>(&r, 1), &log);
  return log.channel("table2.acceleration_m_s2");
}

// A change at t = 0 is the changed plant from the start, bit for bit; a change after the
// end is no change; a change midway follows the first plant up to it and differs after.
TEST(PlantChange, AtZeroIsTheOtherPlantAndAfterTheEndIsNone) {
  const ModelParams before = model_with(), after = model_with({"table.bulk_modulus_pa=4.9e8"});
  const std::size_t n = 4096;
  const auto a0 = run_acc(before, 0.0, &after, n), want0 = run_acc(after, 0.0, nullptr, n);
  EXPECT_EQ(a0, want0);
  const auto late = run_acc(before, 10.0, &after, n), none = run_acc(before, 0.0, nullptr, n);
  EXPECT_EQ(late, none);
  const auto mid = run_acc(before, 0.5, &after, n);
  for (std::size_t k = 0; k < 2048; ++k) ASSERT_EQ(mid[k], none[k]) << k;
  double diff = 0.0;
  for (std::size_t k = 2049; k < n; ++k) diff = std::max(diff, std::abs(mid[k] - none[k]));
  EXPECT_GT(diff, 1e-6);
}

TEST(PlantChange, RefusesAnotherShapeAndBadConfig) {
  Simulator sim(model_with(), SimulationOptions{});
  EXPECT_THROW(sim.change_plant_at(1.0, model_with({"array.tables=3"})), std::invalid_argument);
  EXPECT_THROW(sim.change_plant_at(-1.0, model_with()), std::invalid_argument);
  Config c;
  c.set("simulate.change_at_s=2");
  EXPECT_THROW((void)c.plant_change(), ConfigError);
  c.set("simulate.change=[\"simulate.seed=2\"]");
  EXPECT_THROW((void)c.plant_change(), ConfigError);
  c.set("simulate.change=[\"table.bulk_modulus_pa=-3\"]");
  try {
    (void)c.plant_change();
    ADD_FAILURE() << "a negative bulk modulus was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("table.bulk_modulus_pa"), std::string::npos) << e.what();
  }
  c.set("simulate.change=[\"table.bulk_modulus_pa=4.9e8\"]");
  const auto ch = c.plant_change();
  ASSERT_TRUE(ch.has_value());
  EXPECT_EQ(ch->after.tables[1].bulk_modulus_pa, 4.9e8);
  EXPECT_EQ(c.model().tables[1].bulk_modulus_pa, 7.0e8);
}

}  // namespace
}  // namespace shakearray
