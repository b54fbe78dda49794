#pragma once
// A small dense matrix-vector product, out = M [a; b], for the control tick: the
// zero-order-hold step x <- Phi x + Gamma u, and the sensor and log rows C x.
//
// The tick's products are tiny (20 x 22 for the paper's two tables) and each tick's state
// depends on the last, so what bounds them is the latency of one product, not a
// throughput. M is kept column-major with its rows padded to whole SIMD vectors, and each
// block of rows accumulates over the columns in two interleaved chains of fused
// multiply-adds; the blocks are independent, so the CPU overlaps them.
//
// The vectors are Highway's (Debian's libhwy-dev), compiled for each x86 target it knows
// (SSE2/SSE4, AVX2 with FMA, AVX-512) and chosen at run time for the CPU at hand: one binary
// runs AVX-512 or AVX2/FMA where the CPU has it and SSE2 elsewhere. A fused multiply-add
// rounds once where a multiply and an add round twice, and the sums run in another order
// than Eigen's product, so results differ from Eigen's, and between CPUs, at the rounding
// level: 1e-16 relative per product (README, "Speed", has what that makes of a whole run).

#include <Eigen/Dense>
#include <cstddef>
#include <new>
#include <vector>

namespace shakearray {

/// The kernel's rows are padded to a multiple of this many doubles (one AVX-512 vector; its
/// vectors are capped at that width).
inline constexpr std::size_t kPadLanes = 8;

/// Whether the kernel's dense product of `m` is no slower than a sparse one, by a count of
/// operations measured to order them on this project's machine: a vector multiply-add per
/// block of kPadLanes rows and column, and a call's overhead of about 8, against one per
/// entry not zero and two per row for the sparse product. True for a few tables' sensor and
/// log rows (16 x 20), false for TVC's law (2 x 16, 10 entries) and a large array's rows.
[[nodiscard]] inline bool dense_product_pays(const Eigen::MatrixXd& m) {
  const auto nonzeros = static_cast<double>((m.array() != 0.0).count());
  const auto blocks = static_cast<double>((static_cast<std::size_t>(m.rows()) + kPadLanes - 1) / kPadLanes);
  return blocks * static_cast<double>(m.cols()) + 8.0 <= nonzeros + 2.0 * static_cast<double>(m.rows());
}

/// Storage aligned to a cache line, so that no vector load of the matrix splits over two.
template <class T>
struct CacheAligned {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kAlign); }
  friend bool operator==(const CacheAligned&, const CacheAligned&) noexcept { return true; }
};

class DenseKernel {
 public:
  DenseKernel() = default;
  /// M = [Ma Mb] (Ma: rows x na, Mb: rows x nb; Mb may have no columns).
  explicit DenseKernel(const Eigen::MatrixXd& Ma, const Eigen::MatrixXd& Mb = Eigen::MatrixXd());

  /// out[0, rows) = Ma a + Mb b; a has na entries, b nb. `out` holds rows() values and may
  /// not overlap a or b. Allocates nothing.
  void apply(const double* a, const double* b, double* out) const noexcept;
  void apply(const Eigen::VectorXd& a, Eigen::VectorXd* out) const noexcept { apply(a.data(), nullptr, out->data()); }
  void apply(const Eigen::VectorXd& a, const Eigen::VectorXd& b, Eigen::VectorXd* out) const noexcept {
    apply(a.data(), b.data(), out->data());
  }

  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t cols() const noexcept { return na_ + nb_; }
  [[nodiscard]] bool empty() const noexcept { return rows_ == 0; }
  /// The SIMD target chosen for this CPU (Highway's name: "AVX3", "AVX2", "SSE4", ...).
  [[nodiscard]] static const char* target() noexcept;

 private:
  std::size_t rows_ = 0, padded_ = 0, na_ = 0, nb_ = 0;
  std::vector<double, CacheAligned<double>> m_;  // padded_ x (na + nb), column-major, the padding rows zero
};

}  // namespace shakearray
