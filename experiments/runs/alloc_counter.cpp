// ShakeArray::alloc_counter (alloc_counter.hpp): compiled into the program that links it.
#include "shakearray/experiments/runs/alloc_counter.hpp"

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_allocations{0};
// Counted on the thread that called allocations_during only: a compensator's step() is
// what must not allocate, not the estimator thread beside it (compensators/framework/online_estimator.hpp).
thread_local bool t_counting = false;
std::atomic<long long> g_live{0}, g_peak{0};
}  // namespace

void* operator new(std::size_t n) {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) {
    const long long live = g_live.fetch_add(static_cast<long long>(malloc_usable_size(p)), std::memory_order_relaxed) +
                           static_cast<long long>(malloc_usable_size(p));
    long long peak = g_peak.load(std::memory_order_relaxed);
    while (live > peak && !g_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
    }
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  if (p) g_live.fetch_sub(static_cast<long long>(malloc_usable_size(p)), std::memory_order_relaxed);
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
// The nothrow form (std::get_temporary_buffer, behind std::stable_sort) must come from the
// same malloc as the delete above frees into; the sanitizer's own would not match it.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return operator new(n);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void operator delete(void* p, const std::nothrow_t&) noexcept { operator delete(p); }

namespace shakearray {
long allocations_during(const std::function<void()>& f) {
  g_allocations = 0;
  t_counting = true;
  f();
  t_counting = false;
  return g_allocations.load();
}

long long peak_heap_growth_during(const std::function<void()>& f) {
  const long long start = g_live.load();
  g_peak = start;
  f();
  return g_peak.load() - start;
}
}  // namespace shakearray
