#include "stereocell/core/progress.h"

#include <cmath>
#include <cstdio>
#include <unistd.h>

namespace stereocell {
Progress::Progress(std::string label, std::size_t total, bool quiet)
    : label_(std::move(label)),
      total_(total),
      quiet_(quiet),
      tty_(isatty(fileno(stderr)) != 0) {
  if (quiet_) return;
  if (tty_) {
    Draw(0);
  } else {
    std::fprintf(stderr, "%s: 0/%zu\n", label_.c_str(), total_);
  }
}

Progress::~Progress() { Done(); }

void Progress::Step(std::size_t n) {
  const std::size_t done = done_.fetch_add(n) + n;
  if (quiet_ || !tty_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!finished_) Draw(done);
}

void Progress::Done() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (quiet_) return;
  if (tty_) {
    Draw(total_);
    std::fputc('\n', stderr);
  } else {
    std::fprintf(
        stderr, "%s: %zu/%zu done\n", label_.c_str(), done_.load(), total_);
  }
  std::fflush(stderr);
}

void Progress::Draw(std::size_t done) {
  constexpr int kWidth = 30;
  const double fraction =
      total_ == 0 ? 1.0
                  : static_cast<double>(done) / static_cast<double>(total_);
  const int filled = static_cast<int>(std::lround(fraction * kWidth));
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, ' ');
  std::fprintf(
      stderr, "\r%s [%s] %zu/%zu", label_.c_str(), bar.c_str(), done, total_);
  std::fflush(stderr);
}

}  // namespace stereocell
