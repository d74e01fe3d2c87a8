// A small fork-join pool: Run(job) calls job(c) for every chunk c in [0, num_threads) and returns
// when all have finished. Chunk 0 runs on the calling thread, chunk w on persistent worker w, so a
// pool of n threads starts n - 1 of them. Used by the batch stepper; nothing here knows the task.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hapticsim {

class ThreadPool {
 public:
  // Starts one worker thread from the function it is given; the default is std::thread's
  // constructor. Tests inject a factory that throws at worker k to exercise a failed start.
  using ThreadFactory = std::function<std::thread(std::function<void()>)>;

  // The largest num_threads accepted: 4 x std::thread::hardware_concurrency(), and at least 64
  // (hardware_concurrency may report 0 or 1 in containers). More threads than that only add
  // contention, and an unbounded count can exhaust the machine's process IDs.
  static int MaxThreads();

  // Throws std::invalid_argument "num_threads: must be in [1, <cap>] ..., got <n>" outside
  // [1, MaxThreads()]. When a worker fails to start, the workers already started are stopped and
  // joined before the factory's exception is rethrown (no std::terminate, no hang).
  explicit ThreadPool(int num_threads, ThreadFactory factory = {});
  // Stops and joins every worker. Run is synchronous, so no job is pending at destruction unless
  // another thread is inside Run, which the contract forbids.
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Validates a thread count as the constructor does (for callers that check before building).
  static void CheckThreadCount(int num_threads);

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls job(c) for c in [0, num_threads()), c = 0 on the caller, and waits for all of them. If
  // chunks throw, every chunk still finishes and the exception of the lowest such chunk is
  // rethrown. One caller at a time (not reentrant: a job must not call Run on the same pool).
  void Run(const std::function<void(int)>& job);

 private:
  void Work(int worker);
  void StopAndJoin();

  std::vector<std::thread> workers_;
  std::vector<std::exception_ptr> errors_;  // one slot per chunk, written by its own thread only
  std::mutex mu_;
  std::condition_variable start_cv_;
  std::condition_variable done_cv_;
  const std::function<void(int)>* job_ = nullptr;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
};

}  // namespace hapticsim
