#include "stereocell/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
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

// Two items that each wait for the other to start finish within 10 s;
// false when they ran one after the other.
bool RanConcurrently() {
  std::mutex mutex;
  std::condition_variable changed;
  int started = 0;
  bool both = true;
  ParallelFor(
      2,
      [&](std::size_t) {
        std::unique_lock<std::mutex> lock(mutex);
        ++started;
        changed.notify_all();
        both &= changed.wait_for(
            lock, std::chrono::seconds(10), [&] { return started == 2; });
      },
      2);
  return both;
}

// Two items that each wait for the other to start can only finish on two
// threads: the call with 2 threads gets a second one (from the pool after
// the first call), every time.
TEST(ParallelFor, RunsItemsConcurrentlyOnTheThreadsAskedFor) {
  for (int call = 0; call < 20; ++call) {
    ASSERT_TRUE(RanConcurrently())
        << "call " << call << ": the items ran one after the other";
  }
}

// A child of fork() has none of the parent's pool threads: its calls
// still get a second thread.
TEST(ParallelFor, AForkedChildRunsItemsConcurrently) {
  ASSERT_TRUE(RanConcurrently());  // the parent's pool has its threads
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(RanConcurrently() ? 0 : 1);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "the child's items ran one after the other";
}

// Calls inside items, and calls from several threads at once, each visit
// every index once.
TEST(ParallelFor, NestedAndConcurrentCallsVisitEveryIndex) {
  constexpr std::size_t kSquare = std::size_t{64} * 64;
  std::vector<std::atomic<int>> hits(kSquare);
  auto nested = [&](std::size_t offset) {
    ParallelFor(
        64,
        [&](std::size_t i) {
          ParallelFor(
              64, [&](std::size_t j) { hits[offset + i * 64 + j]++; }, 2);
        },
        2);
  };
  std::vector<std::atomic<int>> more(3 * kSquare);
  std::vector<std::thread> callers;
  for (std::size_t c = 0; c < 3; ++c) {
    callers.emplace_back([&, c] {
      ParallelFor(
          kSquare, [&](std::size_t i) { more[c * kSquare + i]++; }, 3);
    });
  }
  nested(0);
  for (auto& t : callers) t.join();
  for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
  for (const auto& h : more) ASSERT_EQ(h.load(), 1);
}

}  // namespace
}  // namespace stereocell
