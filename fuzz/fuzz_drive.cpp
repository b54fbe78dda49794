// libFuzzer target: drive files (iterate/drive_file.hpp). scripts/fuzz.sh runs it.
#include "entries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  shakearray::fuzz::drive(data, size);
  return 0;
}
