#include "hapticsim/task/batch.hpp"

#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace hapticsim {

// A persistent pool of num_threads - 1 workers. Run(job) calls job(c) for every chunk c in
// [0, num_threads): chunk 0 on the calling thread, chunk w on worker w, and returns when all are done,
// rethrowing the first exception (lowest chunk) if any.
struct BatchStepper::Pool {
  explicit Pool(int num_threads) : errors(static_cast<size_t>(num_threads)) {
    for (int w = 1; w < num_threads; ++w) workers.emplace_back([this, w] { Work(w); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
    }
    start_cv.notify_all();
    for (std::thread& t : workers) t.join();
  }

  void Run(const std::function<void(int)>& fn) {
    for (std::exception_ptr& e : errors) e = nullptr;
    {
      std::lock_guard<std::mutex> lock(mu);
      job = &fn;
      pending = static_cast<int>(workers.size());
      ++generation;
    }
    start_cv.notify_all();
    try {
      fn(0);
    } catch (...) {
      errors[0] = std::current_exception();
    }
    {
      std::unique_lock<std::mutex> lock(mu);
      done_cv.wait(lock, [this] { return pending == 0; });
      job = nullptr;
    }
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  }

  void Work(int w) {
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void(int)>* fn = nullptr;
      {
        std::unique_lock<std::mutex> lock(mu);
        start_cv.wait(lock, [&] { return stop || generation != seen; });
        if (stop) return;
        seen = generation;
        fn = job;
      }
      try {
        (*fn)(w);
      } catch (...) {
        errors[static_cast<size_t>(w)] = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        --pending;
      }
      done_cv.notify_one();
    }
  }

  std::vector<std::thread> workers;
  std::vector<std::exception_ptr> errors;  // one slot per chunk, written by its own thread only
  std::mutex mu;
  std::condition_variable start_cv;
  std::condition_variable done_cv;
  const std::function<void(int)>* job = nullptr;
  std::uint64_t generation = 0;
  int pending = 0;
  bool stop = false;
};

BatchStepper::BatchStepper(const PipeScene& scene, const PipeInsertionParams& params, int num_envs, int num_threads)
    : task_(scene, params), num_threads_(num_threads) {
  if (num_envs < 1) throw std::invalid_argument("num_envs: must be >= 1, got " + std::to_string(num_envs));
  if (num_threads < 1) throw std::invalid_argument("num_threads: must be >= 1, got " + std::to_string(num_threads));
  states_.resize(static_cast<size_t>(num_envs));
  if (num_threads > 1) pool_ = std::make_unique<Pool>(num_threads);
}

BatchStepper::~BatchStepper() = default;

const TaskState& BatchStepper::state(int env) const {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("env: must be in [0, " + std::to_string(num_envs()) + "), got " + std::to_string(env));
  }
  return states_[static_cast<size_t>(env)];
}

void BatchStepper::Reset(int env, const StartState& start, double* obs_row) {
  state(env);  // range check
  task_.Reset(states_[static_cast<size_t>(env)], start, obs_row);
}

void BatchStepper::Step(const double* actions, double* obs, double* rewards, std::uint8_t* terminated,
                        std::uint8_t* truncated, std::uint8_t* success, StepResult* results) {
  if (actions == nullptr || obs == nullptr || rewards == nullptr || terminated == nullptr || truncated == nullptr ||
      success == nullptr) {
    throw std::invalid_argument("BatchStepper::Step: actions, obs, rewards, terminated, truncated and success "
                                "must not be null");
  }
  const int n = num_envs();
  // Everything is checked before any environment is touched, so a throw leaves all states unchanged.
  for (int i = 0; i < n; ++i) {
    if (states_[static_cast<size_t>(i)].done) {
      throw std::logic_error("env " + std::to_string(i) +
                             ": the episode is done (terminated, truncated or never reset); reset it first");
    }
    for (int j = 0; j < 3; ++j) {
      const double a = actions[3 * i + j];
      if (!std::isfinite(a)) {
        throw std::invalid_argument("actions: non-finite value " + std::to_string(a) + " at (" + std::to_string(i) +
                                    ", " + std::to_string(j) + ")");
      }
    }
  }
  const int dim = obs_dim();
  auto step_range = [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      StepResult r;
      task_.Step(states_[static_cast<size_t>(i)], actions + 3 * i, obs + static_cast<std::ptrdiff_t>(i) * dim, &r);
      rewards[i] = r.reward;
      terminated[i] = r.terminated ? 1 : 0;
      truncated[i] = r.truncated ? 1 : 0;
      success[i] = r.success ? 1 : 0;
      if (results != nullptr) results[i] = r;
    }
  };
  if (!pool_ || n == 1) {
    step_range(0, n);
    return;
  }
  // Contiguous chunks, one per thread; each environment's arithmetic is independent of the split.
  const int chunks = num_threads_;
  const std::function<void(int)> job = [&](int c) {
    const int begin = static_cast<int>(static_cast<long long>(n) * c / chunks);
    const int end = static_cast<int>(static_cast<long long>(n) * (c + 1) / chunks);
    step_range(begin, end);
  };
  pool_->Run(job);
}

}  // namespace hapticsim
