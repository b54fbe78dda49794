#pragma once
// A counting global operator new for the whole test binary (alloc_counter.cpp): the
// number of allocations made on the calling thread while `f` runs, and how far the live heap grew above where
// it stood when `f` started (bytes, malloc_usable_size of each block).
#include <functional>

namespace shakearray::testing {
long allocations_during(const std::function<void()>& f);
long long peak_heap_growth_during(const std::function<void()>& f);
}  // namespace shakearray::testing
