#include "stereocell/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace stereocell {
namespace {

TEST(ParallelFor, VisitsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> hits(1001);
    ParallelFor(
        hits.size(), [&](std::size_t i) { hits[i]++; }, threads);
    for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
  }
}

TEST(ParallelFor, RethrowsTheWorkersException) {
  EXPECT_THROW(ParallelFor(
                   50,
                   [](std::size_t i) {
                     if (i == 17) throw std::runtime_error("boom");
                   },
                   2),
               std::runtime_error);
}

}  // namespace
}  // namespace stereocell
