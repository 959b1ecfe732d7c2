#include "stereocell/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <pthread.h>
#include <system_error>
#include <thread>
#include <vector>

namespace stereocell {
namespace {

// One ParallelFor call: its items, handed out by `next`, and who runs them.
struct Job {
  std::size_t n = 0;
  const std::function<void(std::size_t)>* fn = nullptr;
  std::atomic<std::size_t> next{0};
  std::exception_ptr first_error;
  std::mutex error_mutex;
  int helpers_wanted = 0;  // pool threads that may still join (pool mutex)
  int active = 0;          // pool threads running it now (pool mutex)
  std::condition_variable idle;

  // Claims and runs items until none is left.
  void Run() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        (*fn)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        next = n;  // stop handing out work
      }
    }
  }
};

// Threads kept for ParallelFor calls. Starting a thread per call cost 50 to
// 200 us here, a few per cent of a small image's disparity map (six calls);
// the threads are started once, when first wanted, and then wait for work.
// The caller of ParallelFor runs items too, so a call completes even when
// every pool thread is busy (nested calls included): items simply run on
// fewer threads.
class ThreadPool {
 public:
  static ThreadPool& Get() {
    static ThreadPool pool;
    return pool;
  }

  void Run(Job* job, int helpers) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job->helpers_wanted = helpers;
      waiting_.push_back(job);
      wanted_ += helpers;
      // As many threads as all waiting jobs want, within a bound.
      // Without a thread (a process limit), the caller runs the items.
      while (idle_ < wanted_ &&
             static_cast<int>(threads_.size()) < kMaxThreads) {
        try {
          threads_.emplace_back([this] { Work(); });
        } catch (...) {  // std::system_error, std::bad_alloc
          break;
        }
        ++idle_;
      }
    }
    wake_.notify_all();
    job->Run();
    std::unique_lock<std::mutex> lock(mutex_);
    // Helpers that have not come yet find nothing to do: take the job back.
    const auto it = std::find(waiting_.begin(), waiting_.end(), job);
    if (it != waiting_.end()) {
      wanted_ -= job->helpers_wanted;
      waiting_.erase(it);
    }
    job->idle.wait(lock, [&] { return job->active == 0; });
  }

 private:
  static constexpr int kMaxThreads = 256;

  // A child of fork() has none of the pool's threads: it starts a pool
  // of its own (the parent's thread objects are left alone, never joined).
  // The mutex is held across fork() so that the child's copy is whole.
  ThreadPool() {
    pthread_atfork([] { Get().mutex_.lock(); },
                   [] { Get().mutex_.unlock(); },
                   [] {
                     ThreadPool& pool = Get();
                     // NOLINTNEXTLINE(cppcoreguidelines-owning-memory)
                     new std::vector<std::thread>(std::move(pool.threads_));
                     pool.threads_.clear();
                     pool.waiting_.clear();
                     pool.wanted_ = 0;
                     pool.idle_ = 0;
                     pool.mutex_.unlock();
                   });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }

  void Work() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || !waiting_.empty(); });
      if (stop_) return;
      Job* job = waiting_.front();
      if (--job->helpers_wanted == 0) waiting_.pop_front();
      --wanted_;
      --idle_;
      ++job->active;
      lock.unlock();
      job->Run();
      lock.lock();
      ++idle_;
      if (--job->active == 0) job->idle.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job*> waiting_;  // jobs that want more threads
  int wanted_ = 0;            // threads all waiting jobs still want
  int idle_ = 0;              // pool threads waiting for work
  std::vector<std::thread> threads_;
  bool stop_ = false;
};

}  // namespace

int DefaultThreadCount() {
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

void ParallelFor(std::size_t n,
                 const std::function<void(std::size_t)>& fn,
                 int num_threads) {
  if (n == 0) return;
  if (num_threads <= 0) num_threads = DefaultThreadCount();
  const auto threads = static_cast<int>(
      std::min<std::size_t>(n, static_cast<std::size_t>(num_threads)));
  Job job;
  job.n = n;
  job.fn = &fn;
  if (threads <= 1) {
    job.Run();
  } else {
    ThreadPool::Get().Run(&job, threads - 1);
  }
  if (job.first_error) std::rethrow_exception(job.first_error);
}

}  // namespace stereocell
