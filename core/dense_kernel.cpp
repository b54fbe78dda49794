// Highway's per-target compilation: this file is included once per SIMD target by
// foreach_target.h, each time inside that target's namespace (dense_kernel.hpp).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "shakearray/core/dense_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <stdexcept>

#include "shakearray/core/dense_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace shakearray::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// G blocks of rows from row r, each in four chains (the columns modulo 4), so that 4G
// independent multiply-add chains interleave and one product's latency is about a quarter
// of its column count: out[r, r + G lanes) = M [a; b] over the rows that exist (< rows).
template <int G, class D>
HWY_INLINE void Columns(D d, const double* HWY_RESTRICT col, std::size_t padded, const double* HWY_RESTRICT v,
                        std::size_t n, hn::Vec<D> (&acc)[4][G]) {
  const std::size_t lanes = hn::Lanes(d);
  std::size_t c = 0;
  for (; c + 4 <= n; c += 4, col += 4 * padded)
    for (int k = 0; k < 4; ++k) {
      const auto x = hn::Set(d, v[c + static_cast<std::size_t>(k)]);
      for (int g = 0; g < G; ++g)
        acc[k][g] = hn::MulAdd(hn::LoadU(d, col + static_cast<std::size_t>(k) * padded + g * lanes), x, acc[k][g]);
    }
  for (int k = 0; c < n; ++c, ++k, col += padded) {
    const auto x = hn::Set(d, v[c]);
    for (int g = 0; g < G; ++g) acc[k][g] = hn::MulAdd(hn::LoadU(d, col + g * lanes), x, acc[k][g]);
  }
}

template <int G, class D>
HWY_INLINE void Blocks(D d, const double* m, std::size_t padded, std::size_t r, std::size_t rows, std::size_t na,
                       const double* a, std::size_t nb, const double* b, double* out) {
  static_assert(!HWY_HAVE_SCALABLE, "arrays of vectors need fixed-width vectors");
  const std::size_t lanes = hn::Lanes(d);
  hn::Vec<D> acc[4][G];
  for (int k = 0; k < 4; ++k)
    for (int g = 0; g < G; ++g) acc[k][g] = hn::Zero(d);
  Columns<G>(d, m + r, padded, a, na, acc);
  if (nb > 0) Columns<G>(d, m + na * padded + r, padded, b, nb, acc);
  for (int g = 0; g < G; ++g) {
    const auto sum = hn::Add(hn::Add(acc[0][g], acc[1][g]), hn::Add(acc[2][g], acc[3][g]));
    const std::size_t at = r + static_cast<std::size_t>(g) * lanes;
    if (at + lanes <= rows) {
      hn::StoreU(sum, d, out + at);
    } else if (at < rows) {  // the last, partial block: its padding rows are not the caller's
      HWY_ALIGN double tail[hn::MaxLanes(d)];
      hn::Store(sum, d, tail);
      for (std::size_t i = 0; i < rows - at; ++i) out[at + i] = tail[i];
    }
  }
}

// out = [Ma Mb] [a; b], M padded x (na + nb) column-major; the rows past `rows` are zero
// padding, to a multiple of kPadLanes, so that every block of lanes reads within M.
void DenseProduct(const double* m, std::size_t padded, std::size_t rows, std::size_t na, const double* a,
                  std::size_t nb, const double* b, double* out) {
  const hn::CappedTag<double, kPadLanes> d;  // at most kPadLanes: a multiple of every width here
  const std::size_t lanes = hn::Lanes(d);
  std::size_t r = 0;
  for (; r + 3 * lanes < rows; r += 3 * lanes) Blocks<3>(d, m, padded, r, rows, na, a, nb, b, out);
  // The rest, 1 to 3 blocks, the last one maybe partial (within the padding).
  const std::size_t left = (rows - r + lanes - 1) / lanes;
  if (left == 1) Blocks<1>(d, m, padded, r, rows, na, a, nb, b, out);
  if (left == 2) Blocks<2>(d, m, padded, r, rows, na, a, nb, b, out);
  if (left == 3) Blocks<3>(d, m, padded, r, rows, na, a, nb, b, out);
}

}  // namespace shakearray::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace shakearray {

HWY_EXPORT(DenseProduct);

DenseKernel::DenseKernel(const Eigen::MatrixXd& Ma, const Eigen::MatrixXd& Mb)
    : rows_(static_cast<std::size_t>(Ma.rows())),
      na_(static_cast<std::size_t>(Ma.cols())),
      nb_(static_cast<std::size_t>(Mb.cols())) {
  if (Mb.cols() > 0 && Mb.rows() != Ma.rows()) throw std::logic_error("DenseKernel: Ma and Mb differ in rows");
  const std::size_t lanes = kPadLanes;
  padded_ = (rows_ + lanes - 1) / lanes * lanes;
  m_.assign(padded_ * (na_ + nb_), 0.0);
  for (std::size_t c = 0; c < na_ + nb_; ++c)
    for (std::size_t r = 0; r < rows_; ++r)
      m_[c * padded_ + r] = c < na_ ? Ma(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c))
                                    : Mb(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c - na_));
}

void DenseKernel::apply(const double* a, const double* b, double* out) const noexcept {
  if (rows_ == 0) return;
  HWY_DYNAMIC_DISPATCH(DenseProduct)(m_.data(), padded_, rows_, na_, a, nb_, b, out);
}

const char* DenseKernel::target() noexcept {
  return hwy::TargetName(hwy::SupportedAndGeneratedTargets().front());
}

}  // namespace shakearray
#endif  // HWY_ONCE
