#pragma once
// A counting global operator new, for checking that a compensator's step() allocates
// nothing (the conformance suite's "no allocation" check): link ShakeArray::alloc_counter
// into your program, which compiles alloc_counter.cpp into it (a replacement of the global
// operator new and delete, so it belongs in a program, once, not in a library). Then
//   ConformanceOptions opt;
//   opt.count_allocations = shakearray::allocations_during;
// (examples/01_own_compensator.cpp). The tests link it too.
#include <functional>

namespace shakearray {
/// The number of allocations made on the calling thread while `f` runs (other threads,
/// such as an online estimator's worker, are not counted).
long allocations_during(const std::function<void()>& f);
/// How far the live heap grew above where it stood when `f` started, in bytes (the
/// usable size of each block).
long long peak_heap_growth_during(const std::function<void()>& f);
}  // namespace shakearray
