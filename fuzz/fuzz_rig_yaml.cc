// libFuzzer target: rig_yaml (see fuzz_inputs.h).
#include "fuzz/fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  stereocell::fuzz::FuzzInput("rig_yaml", data, size);
  return 0;
}
