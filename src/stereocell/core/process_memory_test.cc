#include "stereocell/core/process_memory.h"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

namespace stereocell {
namespace {

// Touching 200 MB raises the peak by about that much, and a reset brings
// the peak back to what is resident.
TEST(ProcessMemory, PeakFollowsATouchedBlock) {
  if (ResidentMb() < 0) GTEST_SKIP() << "no /proc/self/status here";
  ResetPeakResident();
  const double before = ResidentMb();
  {
    constexpr std::size_t kBytes = std::size_t{200} << 20;
    std::unique_ptr<char[]> block(new char[kBytes]);
    std::memset(block.get(), 1, kBytes);
    EXPECT_GT(ResidentMb() - before, 190.0);
  }
  EXPECT_GT(PeakResidentMb() - before, 190.0);
  ResetPeakResident();
  EXPECT_LT(PeakResidentMb() - ResidentMb(), 50.0);
}

}  // namespace
}  // namespace stereocell
