// libFuzzer target: json_config (see fuzz_inputs.h).
#include "fuzz/fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  stereocell::fuzz::FuzzInput("json_config", data, size);
  return 0;
}
