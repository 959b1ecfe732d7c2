// Every committed fuzz seed and regression (tests/fuzz/seeds/<target>,
// tests/fuzz/regressions/<target>: inputs that once crashed or hung) fed
// again to its target on every build, with the normal compiler: each must
// end with a clean error or a result, never a crash or a stray exception.
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>

#include "fuzz/fuzz_inputs.h"
#include "tests/testing/testing.h"
#include <filesystem>

namespace stereocell::fuzz {
namespace {

TEST(FuzzReplay, EverySeedAndRegressionEndsCleanly) {
  namespace fs = std::filesystem;
  int replayed = 0;
  for (const std::string& target : Targets()) {
    for (const char* kind : {"seeds", "regressions"}) {
      const fs::path dir =
          fs::path(testing::SourceDir()) / "tests/fuzz" / kind / target;
      if (!fs::is_directory(dir)) continue;
      for (const auto& entry : fs::directory_iterator(dir)) {
        const std::string data = io::ReadFile(entry.path().string());
        SCOPED_TRACE(entry.path().string());
        EXPECT_NO_THROW(
            FuzzInput(target,
                      reinterpret_cast<const std::uint8_t*>(data.data()),
                      data.size()));
        ++replayed;
      }
    }
  }
  EXPECT_GE(replayed, 6);  // a seed a target at least
}

}  // namespace
}  // namespace stereocell::fuzz
