// Drive iteration (iterate/), the measured transfer matrix, `shakearray iterate`, the
// online adaptive inverse (compensators/aic.hpp), and a drive file played back.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "alloc_counter.hpp"
#include "shakearray/compensators/aic.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/record.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/iterate_report.hpp"
#include "shakearray/experiments/iterate_run.hpp"
#include "shakearray/experiments/run.hpp"
#include "shakearray/iterate/drive_iteration.hpp"
#include "temp_folder.hpp"
#include "test_support.hpp"

namespace shakearray {
namespace {

using testing::model_with;

// Emits a prescribed correction on table 1, for the correction path's check.
class Inject final : public Compensator {
 public:
  explicit Inject(std::vector<double> u) : u_(std::move(u)) {}
  std::string_view name() const noexcept override { return "inject"; }
  void reset() noexcept override { k_ = 0; }
  void step(const LoopSignals&, std::span<double> d) noexcept override {
    d[0] = k_ < u_.size() ? u_[k_] : 0.0;
    ++k_;
  }
  std::vector<std::string> required_signals() const override { return {}; }

 private:
  std::vector<double> u_;
  std::size_t k_ = 0;
};

// Simulator::digital_loop is the time view's path from a drive correction to the measured
// accelerations: its state space, stepped, gives the logged sensor signals of a run whose
// only input is that correction (the linear model, exact to rounding), with and without a
// computational delay.
TEST(CorrectionPath, TheStateSpaceIsTheTimeViewsResponse) {
  for (int delay : {0, 2}) {
    SimulationOptions o;
    o.sample_rate_hz = 1024.0;
    o.delay_samples = delay;
    const ModelParams m = model_with();
    const std::size_t n = 2048;
    std::vector<double> u(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) u[k] = 0.01 * std::sin(0.05 * static_cast<double>(k)) * (k < 1500);
    const StateSpace S = Simulator(m, o).digital_loop();
    ASSERT_EQ(S.B.cols(), 2);
    Simulator sim(m, o, std::make_unique<Inject>(u));
    const Reference rest = testing::at_rest(o.sample_rate_hz, n);
    TimeHistory log;
    (void)sim.run(std::span<const Reference>(&rest, 1), &log);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(S.A.rows());
    double worst = 0.0, peak = 0.0;
    const auto a1 = log.channel("table1.measured_acceleration_m_s2"), a2 = log.channel("table2.measured_acceleration_m_s2");
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::VectorXd y = S.C * z;
      worst = std::max({worst, std::abs(y(0) - a1[k]), std::abs(y(1) - a2[k])});
      peak = std::max(peak, std::abs(a1[k]));
      Eigen::VectorXd in = Eigen::VectorXd::Zero(2);
      in(0) = u[k];
      z = S.A * z + S.B * in;
    }
    EXPECT_GT(peak, 1e-3) << "delay " << delay;
    EXPECT_LT(worst, 1e-9 * peak) << "delay " << delay;
  }
}

}  // namespace
}  // namespace shakearray
