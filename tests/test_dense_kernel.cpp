// The tick's SIMD product (core/dense_kernel.hpp) against Eigen's, on every SIMD target this
// CPU runs, for the shapes the simulator gives it and the edges of its blocking.
#include <gtest/gtest.h>

#include <hwy/targets.h>

#include <random>

#include "shakearray/core/dense_kernel.hpp"

namespace shakearray {
namespace {

// Every target Highway compiled that this CPU supports, each made the one chosen in turn.
std::vector<int64_t> targets() { return hwy::SupportedAndGeneratedTargets(); }

TEST(DenseKernel, EqualsEigensProductOnEveryTargetAndShape) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<int64_t> all = targets();
  ASSERT_FALSE(all.empty());
  for (int64_t target : all) {
    hwy::SetSupportedTargetsForTest(target);
    for (Eigen::Index rows : {1, 2, 3, 7, 8, 9, 16, 20, 23, 24, 25, 31, 33, 40, 57})
      for (Eigen::Index na : {1, 2, 3, 4, 5, 20, 26})
        for (Eigen::Index nb : {0, 1, 2, 3}) {
          Eigen::MatrixXd Ma = Eigen::MatrixXd::NullaryExpr(rows, na, [&] { return u(rng); });
          Eigen::MatrixXd Mb = Eigen::MatrixXd::NullaryExpr(rows, nb, [&] { return u(rng); });
          const Eigen::VectorXd a = Eigen::VectorXd::NullaryExpr(na, [&] { return u(rng); });
          const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(nb, [&] { return u(rng); });
          const DenseKernel k(Ma, Mb);
          // Past the result, sentinels that the kernel must not touch.
          std::vector<double> out(static_cast<std::size_t>(rows) + 9, 1234.5);
          k.apply(a.data(), nb > 0 ? b.data() : nullptr, out.data());
          Eigen::VectorXd want = Ma * a;
          if (nb > 0) want += Mb * b;
          const double bound = 4.0 * 2.3e-16 * static_cast<double>(na + nb);  // |entries| <= 1
          for (Eigen::Index r = 0; r < rows; ++r)
            EXPECT_NEAR(out[static_cast<std::size_t>(r)], want(r), bound)
                << hwy::TargetName(target) << " rows " << rows << " na " << na << " nb " << nb << " row " << r;
          for (std::size_t r = static_cast<std::size_t>(rows); r < out.size(); ++r)
            ASSERT_EQ(out[r], 1234.5) << hwy::TargetName(target) << ": wrote past its " << rows << " rows";
        }
  }
  hwy::SetSupportedTargetsForTest(0);  // back to what the CPU has
}

TEST(DenseKernel, AnEmptyKernelWritesNothing) {
  const DenseKernel k;
  EXPECT_TRUE(k.empty());
  double out = 3.0;
  k.apply(nullptr, nullptr, &out);
  EXPECT_EQ(out, 3.0);
  EXPECT_NE(std::string(DenseKernel::target()), "");
}

}  // namespace
}  // namespace shakearray
