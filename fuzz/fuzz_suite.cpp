// libFuzzer target: benchmark suites (experiments/suite/suite.hpp). scripts/fuzz.sh runs it.
#include "entries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  shakearray::fuzz::suite(data, size);
  return 0;
}
