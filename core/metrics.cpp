#include "shakearray/core/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <numbers>
#include <stdexcept>

#include "shakearray/core/signal.hpp"

namespace shakearray {

LagCorrelator::LagCorrelator(std::size_t max_lag) : L_(max_lag), F_(8192) {
  while (F_ < 4 * L_ + 4) F_ *= 2;
  B_ = F_ - 2 * L_;
  x_.assign(L_, 0.0);  // x before the record starts
  xs_.assign(F_, 0.0);
  rs_.assign(F_, 0.0);
  S_.assign(F_ / 2 + 1, {0.0, 0.0});
}

void LagCorrelator::push(double x, double r) {
  x_.push_back(x);
  r_.push_back(r);
  ++n_;
  if (r_.size() >= B_ + L_) flush_block(B_);  // x known to L past the block's end
}

namespace {
// The reference's block spectra, by content. Every run of a suite on one record, and every
// table of a run that shares its reference, correlates against the same reference blocks,
// so each block's transform is taken once per thread. A block is looked up by its transform
// length, its length and three of its samples, and used only if all of its samples are
// equal (memcmp): the spectrum used is always the transform of these very samples, so the
// results are the same bit for bit as without it. At most kCapacity blocks are kept (the
// oldest goes first): about 8 MB a thread, a 55 s record's 31 blocks of 7374 samples at
// 4096 Hz for its two channels (acceleration and displacement).
class ReferenceSpectra {
 public:
  static constexpr std::size_t kCapacity = 64;
  const std::vector<std::complex<double>>* find(std::size_t F, const std::vector<double>& r, std::size_t rows) const {
    for (const Entry& e : entries_)
      if (e.F == F && e.block.size() == rows && e.block[0] == r[0] && e.block[rows / 2] == r[rows / 2] &&
          e.block[rows - 1] == r[rows - 1] && std::memcmp(e.block.data(), r.data(), rows * sizeof(double)) == 0)
        return &e.spectrum;
    return nullptr;
  }
  void add(std::size_t F, const std::vector<double>& r, std::size_t rows, const std::vector<std::complex<double>>& R) {
    if (entries_.size() == kCapacity) entries_.pop_front();
    entries_.push_back(Entry{F, std::vector<double>(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(rows)), R});
  }

 private:
  struct Entry {
    std::size_t F;
    std::vector<double> block;
    std::vector<std::complex<double>> spectrum;
  };
  std::deque<Entry> entries_;
};

ReferenceSpectra& reference_spectra() {
  thread_local ReferenceSpectra memo;
  return memo;
}
}  // namespace

void LagCorrelator::flush_block(std::size_t rows) {
  // r over [t0, t0 + rows) against x over [t0 - L, t0 + B + L), zeros past what has come.
  // The sums of all blocks are one inverse transform of the summed cross spectra
  // (linearity), taken once in delay_s().
  const std::size_t nx = std::min(x_.size(), F_);
  std::copy(x_.begin(), x_.begin() + static_cast<std::ptrdiff_t>(nx), xs_.begin());
  std::fill(xs_.begin() + static_cast<std::ptrdiff_t>(nx), xs_.end(), 0.0);
  std::copy(r_.begin(), r_.begin() + static_cast<std::ptrdiff_t>(rows), rs_.begin());
  std::fill(rs_.begin() + static_cast<std::ptrdiff_t>(rows), rs_.begin() + static_cast<std::ptrdiff_t>(B_), 0.0);
  Fft& fft = thread_fft();
  fft.forward_real(xs_, X_);
  ReferenceSpectra& memo = reference_spectra();
  const std::vector<std::complex<double>>* R = rows > 0 ? memo.find(F_, r_, rows) : nullptr;
  if (!R) {
    fft.forward_real(rs_, R_);
    if (rows > 0) memo.add(F_, r_, rows, R_);
    R = &R_;
  }
  for (std::size_t k = 0; k < X_.size(); ++k) S_[k] += X_[k] * std::conj((*R)[k]);
  const auto drop = static_cast<std::ptrdiff_t>(std::min(rows, r_.size()));
  r_.erase(r_.begin(), r_.begin() + drop);
  x_.erase(x_.begin(), x_.begin() + std::min<std::ptrdiff_t>(drop, static_cast<std::ptrdiff_t>(x_.size())));
}

double LagCorrelator::delay_s(double fs) {
  while (!r_.empty()) flush_block(std::min(B_, r_.size()));
  if (n_ < 3) return 0.0;
  // c[k] = sum_u r(t0 + u) x(t0 + u + k - L) over the blocks, no wrap for k <= 2L
  thread_fft().inverse_real(S_, F_, out_);
  const auto max_lag = static_cast<long>(std::min(L_, n_ - 2));
  const auto L = static_cast<long>(L_);
  auto at = [&](long m) { return out_[static_cast<std::size_t>(m + L)]; };
  long best = 0;
  for (long m = -max_lag; m <= max_lag; ++m)
    if (at(m) > at(best)) best = m;
  double frac = 0.0;
  if (best > -max_lag && best < max_lag) {
    const double a = at(best - 1), b = at(best), d = at(best + 1);
    const double den = a - 2.0 * b + d;
    if (den < 0.0) frac = 0.5 * (a - d) / den;
  }
  return (static_cast<double>(best) + frac) / fs;
}

FasDecimator::FasDecimator(double fs, double hi) : D_(1), dt_(1.0 / fs) {
  while (fs / static_cast<double>(2 * D_) >= 4.0 * hi) D_ *= 2;
  dt_ = static_cast<double>(D_) / fs;
  if (D_ == 1) return;
  // Kaiser-window low-pass: cutoff at fs/(2D), transition from hi to fs/D - hi, 140 dB.
  const double A = 140.0, beta = 0.1102 * (A - 8.7);
  const double dw = 2.0 * std::numbers::pi * (fs / static_cast<double>(D_) - 2.0 * hi) / fs;
  const auto c = static_cast<std::size_t>(std::ceil((A - 8.0) / (2.285 * dw) / 2.0));
  const double wc = std::numbers::pi / static_cast<double>(D_);
  h_.resize(2 * c + 1);
  double sum = 0.0;
  for (std::size_t q = 0; q <= 2 * c; ++q) {
    const double j = static_cast<double>(q) - static_cast<double>(c);
    const double u = j / static_cast<double>(c);
    const double sinc = j == 0.0 ? wc / std::numbers::pi : std::sin(wc * j) / (std::numbers::pi * j);
    h_[q] = sinc * kaiser_window(beta, u);
    sum += h_[q];
  }
  for (double& v : h_) v /= sum;  // unit gain at DC
  hist_.assign(2 * h_.size(), 0.0);
}

void FasDecimator::emit() {
  // The newest input is x[m D + c]; y[m] = sum_q h[q] x[m D + c - q] (h is symmetric, so
  // the oldest-first window of the doubled ring can be read in order).
  // h[q] = h[M - 1 - q]: each pair of taps once.
  const std::size_t M = h_.size(), c = M / 2;
  const double* w = hist_.data() + head_ + 1;  // x[m D + c - 2c] .. x[m D + c]
  double y = h_[c] * w[c];
  for (std::size_t q = 0; q < c; ++q) y += h_[q] * (w[q] + w[M - 1 - q]);
  out_.push_back(y);
}

void FasDecimator::push(double x) {
  if (D_ == 1) {
    out_.push_back(x);
    ++n_;
    return;
  }
  // A ring of the last M inputs stored twice (hist_ has 2M slots), so that the window
  // ending at the newest input is contiguous: it is hist_[head_ + 1, head_ + M].
  // (Counters rather than divisions: a push is a few operations, four of them a tick.)
  const std::size_t M = h_.size(), c = M / 2;
  if (++head_ == M) head_ = 0;
  hist_[head_] = x;
  hist_[head_ + M] = x;
  ++n_;
  // Input index n_ - 1 completes output m when m D + c == n_ - 1: the first at c, then every D.
  if (n_ - 1 < c) return;
  if (phase_ == 0) emit();
  if (++phase_ == D_) phase_ = 0;
}

std::vector<double> FasDecimator::finish() {
  if (D_ > 1) {
    const std::size_t outputs = (n_ + D_ - 1) / D_ - taken_;  // y[0] .. y[ceil(n/D) - 1], less those taken
    while (out_.size() < outputs) push(0.0);
    out_.resize(outputs);
  }
  return std::move(out_);
}

std::vector<double> FasDecimator::take(std::size_t n) {
  n = std::min(n, out_.size());
  std::vector<double> head(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n));
  out_.erase(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n));
  taken_ += n;
  return head;
}

namespace {
// The FAS error's numerator and denominator sums over one record (or segment).
void fas_sums(const FourierAmplitude& X, const FourierAmplitude& R, double lo, double hi, double* se, double* sr) {
  for (std::size_t k = 0; k < X.f_hz.size(); ++k) {
    if (X.f_hz[k] < lo || X.f_hz[k] > hi) continue;
    *se += std::pow(X.amplitude[k] - R.amplitude[k], 2);
    *sr += std::pow(R.amplitude[k], 2);
  }
}
void fas_sums(const std::vector<double>& x, const std::vector<double>& r, double dt, double lo, double hi, double* se,
              double* sr) {
  fas_sums(fourier_amplitude_spectrum(x, dt), fourier_amplitude_spectrum(r, dt), lo, hi, se, sr);
}

// The reference's segment spectra, by content (as ReferenceSpectra): every run of a suite
// on one record, and every table of a run that shares its reference, decimates and
// transforms the same reference. An entry is used only if the sample rate, the band's top
// (the decimator's design) and every raw sample are equal, so the spectra are those of
// these very samples: the results are the same bit for bit. At most kCapacity entries
// (the oldest goes first): a 55 s record at 4096 Hz is about 2 MB.
class ReferenceFas {
 public:
  static constexpr std::size_t kCapacity = 8;
  const std::vector<FourierAmplitude>& get(double fs, double hi, const std::vector<double>& raw) {
    for (const Entry& e : entries_)
      if (e.fs == fs && e.hi == hi && e.raw.size() == raw.size() &&
          (raw.empty() || std::memcmp(e.raw.data(), raw.data(), raw.size() * sizeof(double)) == 0))
        return e.segments;
    // As MetricsAccumulator::write takes a segment: once more than a segment is ready.
    Entry e{fs, hi, raw, {}};
    FasDecimator d(fs, hi);
    for (double v : raw) {
      d.push(v);
      if (d.ready() > kFasSegment) e.segments.push_back(fourier_amplitude_spectrum(d.take(kFasSegment), d.dt_s()));
    }
    const double dt = d.dt_s();
    e.segments.push_back(fourier_amplitude_spectrum(d.finish(), dt));
    if (entries_.size() == kCapacity) entries_.pop_front();
    entries_.push_back(std::move(e));
    return entries_.back().segments;
  }

 private:
  struct Entry {
    double fs, hi;
    std::vector<double> raw;
    std::vector<FourierAmplitude> segments;
  };
  std::deque<Entry> entries_;
};

ReferenceFas& reference_fas() {
  thread_local ReferenceFas memo;
  return memo;
}

std::size_t lag_samples(double max_lag_s, double fs) {
  return static_cast<std::size_t>(std::max(0.0, std::floor(max_lag_s * fs)));
}
}  // namespace

double cross_correlation_delay(const std::vector<double>& x, const std::vector<double>& r, double fs,
                               double max_lag_s) {
  LagCorrelator c(lag_samples(max_lag_s, fs));
  const std::size_t n = std::min(x.size(), r.size());
  for (std::size_t k = 0; k < n; ++k) c.push(x[k], r[k]);
  return c.delay_s(fs);
}

void TrackingSums::add(double x, double r) noexcept {
  const double e = x - r;
  se += e * e;
  sr += r * r;
  pe = std::max(pe, std::abs(e));
  pr = std::max(pr, std::abs(r));
  px = std::max(px, std::abs(x));
  ++n;
}

SignalTracking TrackingSums::result(double delay) const noexcept {
  SignalTracking t;
  t.rms_error = n ? std::sqrt(se / static_cast<double>(n)) : 0.0;
  t.nrms_error_percent = sr > 0.0 ? 100.0 * std::sqrt(se / sr) : 0.0;
  t.peak_error = pe;
  t.normalized_peak_error_percent = pr > 0.0 ? 100.0 * pe / pr : 0.0;
  t.time_delay_ms = 1e3 * delay;
  return t;
}

SignalTracking tracking(const std::vector<double>& x, const std::vector<double>& r, double fs) {
  TrackingSums s;
  for (std::size_t k = 0; k < std::min(x.size(), r.size()); ++k) s.add(x[k], r[k]);
  return s.result(cross_correlation_delay(x, r, fs, 0.1));
}

double fas_error_percent(const std::vector<double>& x, const std::vector<double>& r, double fs, double lo, double hi) {
  FasDecimator dx(fs, hi), dr(fs, hi);
  const std::size_t n = std::min(x.size(), r.size());
  double se = 0.0, sr = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    dx.push(x[k]);
    dr.push(r[k]);
    if (dx.ready() > kFasSegment) fas_sums(dx.take(kFasSegment), dr.take(kFasSegment), dx.dt_s(), lo, hi, &se, &sr);
  }
  fas_sums(dx.finish(), dr.finish(), dx.dt_s(), lo, hi, &se, &sr);
  return sr > 0.0 ? 100.0 * std::sqrt(se / sr) : 0.0;
}

void MetricsAccumulator::begin(const std::vector<std::string>& channels, double fs_hz, int n_tables,
                               std::size_t max_rows) {
  fs_ = fs_hz;
  N_ = n_tables;
  width_ = channels.size();
  rows_ = 0;
  // the tables' channels first; a specimen's points (simulator.hpp) may follow
  if (width_ < static_cast<std::size_t>(n_tables) * kChannelsPerTable)
    throw std::logic_error("MetricsAccumulator: rows of " + std::to_string(width_) + " values for " +
                           std::to_string(n_tables) + " tables");
  tables_.clear();
  for (int i = 0; i < N_; ++i)
    tables_.push_back(Table{{},
                            {},
                            0.0,
                            LagCorrelator(lag_samples(0.1, fs_)),
                            LagCorrelator(lag_samples(0.1, fs_)),
                            FasDecimator(fs_, hi_),
                            FasDecimator(fs_, hi_),
                            0.0,
                            0.0,
                            {},
                            {}});
  defer_reference_ = max_rows > 0 && static_cast<std::size_t>(N_) * max_rows <= kDeferredReferenceValues;
  if (defer_reference_)
    for (Table& t : tables_) t.ref_raw.reserve(max_rows);
  const auto pairs = static_cast<std::size_t>(N_) * static_cast<std::size_t>(N_ - 1) / 2;
  sync_a_.assign(pairs, 0.0);
  sync_d_.assign(pairs, 0.0);
}

void MetricsAccumulator::write(const double* rows, std::size_t n_rows) {
  constexpr int kA = static_cast<int>(Channel::kAcceleration), kRa = static_cast<int>(Channel::kReferenceAcceleration),
                kD = static_cast<int>(Channel::kDisplacement), kRd = static_cast<int>(Channel::kReferenceDisplacement),
                kU = static_cast<int>(Channel::kDrive);
  for (std::size_t k = 0; k < n_rows; ++k) {
    const double* row = rows + k * width_;
    for (int i = 0; i < N_; ++i) {
      const double* c = row + static_cast<std::ptrdiff_t>(i) * kChannelsPerTable;
      Table& t = tables_[static_cast<std::size_t>(i)];
      t.acc.add(c[kA], c[kRa]);
      t.disp.add(c[kD], c[kRd]);
      t.peak_drive = std::max(t.peak_drive, std::abs(c[kU]));
      t.acc_lag.push(c[kA], c[kRa]);
      if (displacement_delay_) t.disp_lag.push(c[kD], c[kRd]);
      t.fas_x.push(c[kA]);
      // A full segment (and at least one sample after it, so that a run of exactly one
      // segment is taken whole at the end): its sums (or, deferred, its spectrum), and it
      // is dropped.
      if (defer_reference_) {
        t.ref_raw.push_back(c[kRa]);
        if (t.fas_x.ready() > kFasSegment)
          t.x_segments.push_back(fourier_amplitude_spectrum(t.fas_x.take(kFasSegment), t.fas_x.dt_s()));
      } else {
        t.fas_r.push(c[kRa]);
        if (t.fas_x.ready() > kFasSegment)
          fas_sums(t.fas_x.take(kFasSegment), t.fas_r.take(kFasSegment), t.fas_x.dt_s(), lo_, hi_, &t.fas_se,
                   &t.fas_sr);
      }
    }
    std::size_t p = 0;
    for (int i = 0; i < N_; ++i) {
      const double* ci = row + static_cast<std::ptrdiff_t>(i) * kChannelsPerTable;
      const double eai = ci[kA] - ci[kRa], edi = ci[kD] - ci[kRd];
      for (int j = i + 1; j < N_; ++j, ++p) {
        const double* cj = row + static_cast<std::ptrdiff_t>(j) * kChannelsPerTable;
        const double ea = eai - (cj[kA] - cj[kRa]), ed = edi - (cj[kD] - cj[kRd]);
        sync_a_[p] += ea * ea;
        sync_d_[p] += ed * ed;
      }
    }
  }
  rows_ += n_rows;
}

void MetricsAccumulator::end() {
  RunMetrics m;
  m.band_lo_hz = lo_;
  m.band_hi_hz = hi_;
  for (Table& t : tables_) {
    TableMetrics tm;
    tm.acceleration = t.acc.result(t.acc_lag.delay_s(fs_));
    tm.displacement = t.disp.result(displacement_delay_ ? t.disp_lag.delay_s(fs_) : std::nan(""));
    const double dt = t.fas_x.dt_s();
    if (defer_reference_) {
      // The segments' sums in order, as write() would have taken them.
      t.x_segments.push_back(fourier_amplitude_spectrum(t.fas_x.finish(), dt));
      const std::vector<FourierAmplitude>& R = reference_fas().get(fs_, hi_, t.ref_raw);
      for (std::size_t s = 0; s < t.x_segments.size(); ++s) fas_sums(t.x_segments[s], R[s], lo_, hi_, &t.fas_se, &t.fas_sr);
    } else {
      fas_sums(t.fas_x.finish(), t.fas_r.finish(), dt, lo_, hi_, &t.fas_se, &t.fas_sr);
    }
    tm.fas_error_percent = t.fas_sr > 0.0 ? 100.0 * std::sqrt(t.fas_se / t.fas_sr) : 0.0;
    tm.peak_acceleration_m_s2 = t.acc.px;
    tm.peak_displacement_m = t.disp.px;
    tm.peak_drive = t.peak_drive;
    m.tables.push_back(tm);
  }
  const double n = static_cast<double>(rows_);
  std::size_t p = 0;
  for (int i = 0; i < N_; ++i)
    for (int j = i + 1; j < N_; ++j, ++p) {
      SyncMetrics s;
      s.table_a = i;
      s.table_b = j;
      s.acceleration_rms_m_s2 = rows_ ? std::sqrt(sync_a_[p] / n) : 0.0;
      s.displacement_rms_m = rows_ ? std::sqrt(sync_d_[p] / n) : 0.0;
      const Table& ti = tables_[static_cast<std::size_t>(i)];
      const double na = rows_ ? std::sqrt(ti.acc.sr / n) : 0.0, nd = rows_ ? std::sqrt(ti.disp.sr / n) : 0.0;
      s.acceleration_percent = na > 0.0 ? 100.0 * s.acceleration_rms_m_s2 / na : 0.0;
      s.displacement_percent = nd > 0.0 ? 100.0 * s.displacement_rms_m / nd : 0.0;
      m.sync.push_back(s);
    }
  result_ = std::move(m);
}

RunMetrics compute_metrics(const TimeHistory& log, double lo, double hi) {
  MetricsAccumulator acc(lo, hi);
  acc.begin(log.channels, log.fs_hz, log.n_tables, log.samples);
  acc.write(log.data.data(), log.samples);
  acc.end();
  return acc.metrics();
}

double worst_acceleration_nrms_percent(const RunMetrics& m) noexcept {
  double w = 0.0;
  for (const TableMetrics& t : m.tables) w = std::max(w, t.acceleration.nrms_error_percent);
  return w;
}

}  // namespace shakearray
