#include "hapticsim/common/thread_pool.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace hapticsim {

int ThreadPool::MaxThreads() {
  const unsigned hw = std::thread::hardware_concurrency();
  return std::max(64, 4 * static_cast<int>(std::min(hw, 1u << 20)));
}

void ThreadPool::CheckThreadCount(int num_threads) {
  const int cap = MaxThreads();
  if (num_threads < 1 || num_threads > cap) {
    throw std::invalid_argument("num_threads: must be in [1, " + std::to_string(cap) +
                                "] (4 x hardware concurrency, at least 64), got " + std::to_string(num_threads));
  }
}

ThreadPool::ThreadPool(int num_threads, ThreadFactory factory) {
  CheckThreadCount(num_threads);
  errors_.resize(static_cast<size_t>(num_threads));
  if (!factory) {
    factory = [](std::function<void()> body) { return std::thread(std::move(body)); };
  }
  workers_.reserve(static_cast<size_t>(num_threads - 1));
  try {
    for (int w = 1; w < num_threads; ++w) workers_.push_back(factory([this, w] { Work(w); }));
  } catch (...) {
    StopAndJoin();
    throw;
  }
}

ThreadPool::~ThreadPool() { StopAndJoin(); }

void ThreadPool::StopAndJoin() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
}

void ThreadPool::Run(const std::function<void(int)>& job) {
  for (std::exception_ptr& e : errors_) e = nullptr;
  {
    std::lock_guard<std::mutex> lock(mu_);
    job_ = &job;
    pending_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  start_cv_.notify_all();
  try {
    job(0);
  } catch (...) {
    errors_[0] = std::current_exception();
  }
  {
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
  }
  for (const std::exception_ptr& e : errors_) {
    if (e) std::rethrow_exception(e);
  }
}

void ThreadPool::Work(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    const std::function<void(int)>* job = nullptr;
    {
      std::unique_lock<std::mutex> lock(mu_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      job = job_;
    }
    try {
      (*job)(worker);
    } catch (...) {
      errors_[static_cast<size_t>(worker)] = std::current_exception();
    }
    bool last = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last = --pending_ == 0;
    }
    if (last) done_cv_.notify_one();
  }
}

}  // namespace hapticsim
