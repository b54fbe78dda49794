// libFuzzer target: lab lvm (fuzz/entries.hpp). scripts/fuzz.sh runs it.
#include "entries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  shakearray::fuzz::lab_lvm(data, size);
  return 0;
}
