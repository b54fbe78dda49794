// libFuzzer target: TOML configurations (core/config.hpp). scripts/fuzz.sh runs it.
#include "entries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  shakearray::fuzz::config(data, size);
  return 0;
}
