#include "hapticsim/env/batch.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>

namespace hapticsim {

template <typename Task>
BasicBatchStepper<Task>::BasicBatchStepper(const PipeScene& scene, const Params& params, int num_envs, int num_threads)
    : task_(scene, params), num_threads_(num_threads) {
  if (num_envs < 1) throw std::invalid_argument("num_envs: must be >= 1, got " + std::to_string(num_envs));
  ThreadPool::CheckThreadCount(num_threads);
  states_.resize(static_cast<size_t>(num_envs));
  if (num_threads > 1) pool_ = std::make_unique<ThreadPool>(num_threads);
}

template <typename Task>
BasicBatchStepper<Task>::~BasicBatchStepper() = default;

template <typename Task>
const typename BasicBatchStepper<Task>::State& BasicBatchStepper<Task>::state(int env) const {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("env: must be in [0, " + std::to_string(num_envs()) + "), got " + std::to_string(env));
  }
  return states_[static_cast<size_t>(env)];
}

template <typename Task>
std::vector<double> BasicBatchStepper<Task>::GetState(int env) const {
  return GetTaskState(state(env));
}

template <typename Task>
void BasicBatchStepper<Task>::SetState(int env, const double* data, std::size_t size) {
  state(env);  // range check
  SetTaskState(states_[static_cast<size_t>(env)], data, size);
}

template <typename Task>
std::vector<double> BasicBatchStepper<Task>::GetStates() const {
  const auto width = static_cast<std::size_t>(kStateSize);
  std::vector<double> out(states_.size() * width);
  for (std::size_t i = 0; i < states_.size(); ++i) GetTaskState(states_[i], out.data() + i * width);
  return out;
}

template <typename Task>
void BasicBatchStepper<Task>::SetStates(const double* data, std::size_t rows, std::size_t cols) {
  if (rows != states_.size() || cols != static_cast<std::size_t>(kStateSize)) {
    throw std::invalid_argument("states: expected (" + std::to_string(states_.size()) + ", " +
                                std::to_string(kStateSize) + "), got (" + std::to_string(rows) + ", " +
                                std::to_string(cols) + ")");
  }
  if (data == nullptr) throw std::invalid_argument("states: must not be null");
  std::vector<State> next(states_.size());
  for (std::size_t i = 0; i < rows; ++i) {
    try {
      SetTaskState(next[i], data + i * cols, cols);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("env " + std::to_string(i) + ": " + e.what());
    }
  }
  states_ = std::move(next);
}

template <typename Task>
void BasicBatchStepper<Task>::Reset(int env, const Start& start, double* obs_row) {
  state(env);  // range check
  task_.Reset(states_[static_cast<size_t>(env)], start, obs_row);
}

template <typename Task>
void BasicBatchStepper<Task>::Step(const double* actions, double* obs, double* rewards, std::uint8_t* terminated,
                                   std::uint8_t* truncated, std::uint8_t* success, Result* results,
                                   std::string* refusals) {
  if (actions == nullptr || obs == nullptr || rewards == nullptr || terminated == nullptr || truncated == nullptr ||
      success == nullptr) {
    throw std::invalid_argument(std::string(Traits::kName) +
                                "::Step: actions, obs, rewards, terminated, truncated and success must not be null");
  }
  const int n = num_envs();
  // Everything is checked before any environment is touched, so a throw leaves all states unchanged.
  for (int i = 0; i < n; ++i) {
    if (states_[static_cast<size_t>(i)].done) {
      throw std::logic_error("env " + std::to_string(i) +
                             ": the episode is done (terminated, truncated or never reset); reset it first");
    }
    for (int j = 0; j < kActionDim; ++j) {
      const double a = actions[kActionDim * i + j];
      if (!std::isfinite(a)) {
        throw std::invalid_argument("actions: non-finite value " + std::to_string(a) + " at (" + std::to_string(i) +
                                    ", " + std::to_string(j) + ")");
      }
    }
  }
  const int dim = obs_dim();
  auto step_range = [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      Result r;
      std::string refusal;
      Traits::Step(task_, states_[static_cast<size_t>(i)], actions + kActionDim * i,
                   obs + static_cast<std::ptrdiff_t>(i) * dim, &r, &refusal);
      if (refusals != nullptr) refusals[i] = std::move(refusal);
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

template class BasicBatchStepper<PipeInsertionTask>;
template class BasicBatchStepper<PipeInsertion6DTask>;

}  // namespace hapticsim
