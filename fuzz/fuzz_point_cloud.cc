// libFuzzer target: point_cloud (see fuzz_inputs.h).
#include "fuzz/fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  stereocell::fuzz::FuzzInput("point_cloud", data, size);
  return 0;
}
