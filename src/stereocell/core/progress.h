// Progress reporting for long work: a bar with a counter on stderr.
//
// On a terminal the bar redraws in place; when stderr is not a terminal (a
// log file, CI) it prints one line at the start and one at the end, so logs
// stay readable. Quiet mode prints nothing. Thread-safe: Step() may be called
// from worker threads.
#pragma once

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>

namespace stereocell {

class Progress {
 public:
  // `label` names the work ("detecting boards"); `total` counts its steps.
  Progress(std::string label, std::size_t total, bool quiet);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  // Finishes the bar if Done() was not called.
  ~Progress();

  // Marks `n` more steps done.
  void Step(std::size_t n = 1);
  // Completes the bar and ends its line.
  void Done();

 private:
  void Draw(std::size_t done);

  std::string label_;
  std::size_t total_;
  bool quiet_;
  bool tty_;
  bool finished_ = false;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
};

}  // namespace stereocell
