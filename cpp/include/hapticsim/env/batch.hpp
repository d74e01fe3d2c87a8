// N pipe-insertion environments in one call on contiguous arrays (the batched stepper behind the
// Python VecEnvs). Each environment is a task state; all share one immutable task. One class
// template for both tasks: BatchStepper (the 3-DOF PipeInsertionTask) and BatchStepper6D (the 6-DOF
// PipeInsertion6DTask); BatchTraits names each task's types, action width and state array size.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hapticsim/common/thread_pool.hpp"
#include "hapticsim/env/pipe_insertion.hpp"
#include "hapticsim/env/pipe_insertion_6d.hpp"
#include "hapticsim/env/state_io.hpp"
#include "hapticsim/env/state_io_6d.hpp"

namespace hapticsim {

template <typename Task>
struct BatchTraits;

template <>
struct BatchTraits<PipeInsertionTask> {
  using Params = PipeInsertionParams;
  using State = TaskState;
  using Start = StartState;
  using Result = StepResult;
  static constexpr int kActionDim = 3;
  static constexpr int kStateSize = kTaskStateSize;
  static constexpr const char* kName = "BatchStepper";
  // One environment's step in the batch (the 3-DOF task refuses no tick: `refusal` stays empty).
  static void Step(const PipeInsertionTask& task, State& state, const double* action, double* obs, Result* result,
                   std::string* /*refusal*/) {
    task.Step(state, action, obs, result);
  }
};

template <>
struct BatchTraits<PipeInsertion6DTask> {
  using Params = PipeInsertion6DParams;
  using State = TaskState6D;
  using Start = StartState6D;
  using Result = StepResult6D;
  static constexpr int kActionDim = kActionDim6D;
  static constexpr int kStateSize = kTaskState6DSize;
  static constexpr const char* kName = "BatchStepper6D";
  // A tick the body refuses truncates that environment's episode (PipeInsertion6DTask::StepOrTruncate):
  // the other environments step on.
  static void Step(const PipeInsertion6DTask& task, State& state, const double* action, double* obs, Result* result,
                   std::string* refusal) {
    task.StepOrTruncate(state, action, obs, result, refusal);
  }
};

// N environments stepped in one call on contiguous arrays, optionally on worker threads; the
// result is bit-for-bit independent of the thread count. No auto-reset: the caller resets done
// environments (the Python VecEnv does, with SB3's semantics).
template <typename Task>
class BasicBatchStepper {
 public:
  using Traits = BatchTraits<Task>;
  using Params = typename Traits::Params;
  using State = typename Traits::State;
  using Start = typename Traits::Start;
  using Result = typename Traits::Result;
  static constexpr int kActionDim = Traits::kActionDim;
  static constexpr int kStateSize = Traits::kStateSize;

  // num_envs >= 1; num_threads in [1, ThreadPool::MaxThreads()] (std::invalid_argument otherwise).
  BasicBatchStepper(const PipeScene& scene, const Params& params, int num_envs, int num_threads = 1);
  ~BasicBatchStepper();
  BasicBatchStepper(const BasicBatchStepper&) = delete;
  BasicBatchStepper& operator=(const BasicBatchStepper&) = delete;

  int num_envs() const { return static_cast<int>(states_.size()); }
  int obs_dim() const { return task_.obs_dim(); }
  int num_threads() const { return num_threads_; }
  const Task& task() const { return task_; }
  const State& state(int env) const;

  // Environment `env`'s state as its state array (kStateSize doubles: state_io.hpp, state_io_6d.hpp),
  // and back; SetState throws std::out_of_range for a bad env and std::invalid_argument naming the
  // field (state unchanged).
  std::vector<double> GetState(int env) const;
  void SetState(int env, const double* data, std::size_t size);
  // Every environment's state, num_envs x kStateSize row-major (row i = GetState(i)), and back:
  // SetStates checks the shape and every row before it changes any (the message names the env).
  std::vector<double> GetStates() const;
  void SetStates(const double* data, std::size_t rows, std::size_t cols);

  void Reset(int env, const Start& start, double* obs_row);
  // actions: num_envs x kActionDim row-major; obs: num_envs x obs_dim; the per-env outputs num_envs each.
  // refusals (optional, num_envs): the message of a tick refused at this step ("" for none; the 6-DOF
  // task's refused tick truncates its environment's episode, BatchTraits::Step).
  void Step(const double* actions, double* obs, double* rewards, std::uint8_t* terminated, std::uint8_t* truncated,
            std::uint8_t* success, Result* results = nullptr, std::string* refusals = nullptr);

 private:
  Task task_;
  std::vector<State> states_;
  int num_threads_;
  std::unique_ptr<ThreadPool> pool_;  // num_threads - 1 workers; the caller runs chunk 0
};

extern template class BasicBatchStepper<PipeInsertionTask>;
extern template class BasicBatchStepper<PipeInsertion6DTask>;

using BatchStepper = BasicBatchStepper<PipeInsertionTask>;
using BatchStepper6D = BasicBatchStepper<PipeInsertion6DTask>;

}  // namespace hapticsim
