// The 1 kHz haptic loop of the demonstration phase (paper Sec. 3.1-3.4): one
// policy (decision) step of the pipe-insertion task with the operator's force held over the step,
// the contact computed every haptic tick by the task itself, and per tick the feedback force to
// render on the device, made safe for a person holding a real robot.
//
// Physics: exactly PipeInsertionTask::Step (the loop calls it with a tick hook), so states,
// observations and rewards are bit-identical to the environment's. The safety layer shapes only the
// feedback channel (what the device renders), never the simulated contact.
//
// Feedback per tick (SafeFeedback): the tick's contact force on the handle
// (HandleTickOutput::contact_force_n, what the wall exerts on the pipe, N, world), then
//   1. non-finite  -> zero at once (counted as a non-finite event and logged);
//   2. clamped to feedback_limit_n in norm (direction kept);
//   3. rate-limited: its change from the previous tick's rendered force is at most
//      feedback_rate_limit_n_per_tick in norm (a drop to zero by rules 1 or 4 is not rate-limited:
//      removing force is always safe).
//   4. in real-time mode a tick whose compute did not finish within tick_budget_s of its start
//      renders zero (counted as an overrun and logged).
//
// Timing. Simulated time (realtime = false, the default): no sleeping, deterministic; tick periods
// are not measured (TickStats::periods = 0). Real time: the loop keeps a 1 kHz schedule across
// steps; tick k of a step waits (std::this_thread::sleep_until on steady_clock) until the step's
// slot start + k*dt_s, where the slot start is the previous step's end of schedule, or "now" when
// that is already more than one tick in the past (first step, or the caller paused: the schedule
// resynchronises instead of bursting to catch up). Every tick's period (start to start, across
// steps) is recorded; TickStats gives median/p99/max in microseconds. Every real-time tick's compute
// (its start to its feedback being ready) goes into a TimingHistogram: TickStats gives its
// median/p99 with 1 us resolution (timing_histogram.hpp) and its exact max.
//
// Real-time scheduling (realtime_priority > 0, real-time mode only): the calling thread runs at
// SCHED_FIFO realtime_priority for the duration of every Step, and of every Idle that answers a
// bridge itself (one without a receive thread; otherwise Idle only sleeps) (ScopedRealtime,
// realtime_thread.hpp) and is restored after, so a browser or a device process on the same cores
// cannot preempt a tick's compute, while the caller's own code between steps keeps its normal
// priority. When the OS refuses, the loop runs at normal priority and says so in TickStats
// (realtime_priority_applied false, realtime_priority_refusal the OS's message); it never fails.
//
// Device bridge (optional, AttachBridge). Each tick's rendered force becomes the bridge's reply
// (SetReply) as soon as it is computed (after the tick's compute is timed), so a bridge with a
// receive thread (DeviceBridge::StartReceiver, the normal case) answers every datagram at once with a
// force at most one tick old. A bridge without one is answered by the loop's thread: in real time it
// waits for each tick's slot inside DeviceBridge::ServiceUntil instead of sleeping, and at the end of
// a step it answers what is waiting; in simulated time it answers what is waiting after every tick.
// Idle() sets zero force and DeviceBridge::kFlagNotStepping (and waits in ServiceUntil the same way).
#pragma once

#include <Eigen/Core>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "hapticsim/dci/device_bridge.hpp"
#include "hapticsim/dci/realtime_thread.hpp"
#include "hapticsim/dci/timing_histogram.hpp"
#include "hapticsim/env/pipe_insertion.hpp"

namespace hapticsim {

struct HapticLoopParams {
  bool realtime = false;                         // pace the ticks at dt_s of the task (1 kHz)
  double feedback_limit_n = 100.0;               // max |rendered force| (N), > 0
  double feedback_rate_limit_n_per_tick = 20.0;  // max |change| per tick (N), > 0
  double tick_budget_s = 0.001;                  // compute budget of one tick (= dt_s), > 0
  int realtime_priority = 0;                     // SCHED_FIFO priority inside Step/Idle, 1..99; 0 = normal

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

// What the safety rules did to one tick's feedback.
struct FeedbackFlags {
  bool non_finite = false;
  bool clamped = false;
  bool rate_limited = false;
};

// Rules 1-3 above: the force to render this tick given the raw contact force and the force
// rendered on the previous tick. Pure function (tested directly).
Eigen::Vector3d SafeFeedback(const Eigen::Vector3d& raw_force_n, const Eigen::Vector3d& previous_rendered_n,
                             const HapticLoopParams& params, FeedbackFlags* flags = nullptr);

struct TickStats {
  std::int64_t ticks = 0;         // ticks run since the last ResetStats
  std::int64_t periods = 0;       // tick periods measured (real-time mode only)
  double median_period_us = 0.0;  // of the measured periods (0 when none)
  double p99_period_us = 0.0;
  double max_period_us = 0.0;
  std::int64_t overruns = 0;  // real-time ticks whose compute exceeded tick_budget_s
  std::int64_t non_finite_events = 0;
  std::int64_t clamped_ticks = 0;
  std::int64_t rate_limited_ticks = 0;
  double max_compute_us = 0.0;       // longest tick compute (real-time mode only)
  std::int64_t compute_samples = 0;  // tick computes measured (real-time mode only)
  double median_compute_us = 0.0;    // of the measured computes, 1 us resolution (0 when none)
  double p99_compute_us = 0.0;       // 99th percentile, 1 us resolution
  // Real-time scheduling (realtime_priority > 0, real-time mode): true when at least one Step or Idle
  // ran at SCHED_FIFO realtime_priority and none was refused; the first refusal's message otherwise.
  bool realtime_priority_applied = false;
  std::string realtime_priority_refusal;
};

// One logged safety event (overrun or non-finite feedback).
struct TickEvent {
  std::int64_t tick = 0;  // index since the last ResetStats
  std::string kind;       // "overrun" or "non_finite"
  double value = 0.0;     // overrun: compute time (us); non_finite: 0
};

class HapticLoop {
 public:
  static constexpr size_t kMaxLoggedEvents = 1000;  // older events are kept, later ones only counted

  // `task` must outlive the loop.
  HapticLoop(const PipeInsertionTask& task, const HapticLoopParams& params = HapticLoopParams());

  const PipeInsertionTask& task() const { return task_; }
  const HapticLoopParams& params() const { return params_; }

  // One decision step: `action` held over the step's ticks (PipeInsertionTask::Step's contract and
  // errors). `feedback_per_tick`, if not null, is resized to (ticks run, 3): the safe force
  // rendered at each tick (decision_period_ticks rows, fewer on the success step).
  void Step(TaskState& state, const double* action, double* obs, StepResult* result,
            Eigen::Matrix<double, Eigen::Dynamic, 3>* feedback_per_tick);

  // The force rendered on the last tick (N, world); zero before the first step.
  const Eigen::Vector3d& last_feedback_n() const { return previous_feedback_; }

  // Sets `bridge`'s reply (not owned; must outlive the loop or be detached with nullptr) every tick,
  // and answers it from the thread that calls Step and Idle unless its receive thread runs; nullptr
  // detaches. Call between steps only.
  void AttachBridge(DeviceBridge* bridge) { bridge_ = bridge; }
  DeviceBridge* bridge() const { return bridge_; }
  // Waits `seconds` of wall-clock time (>= 0, else std::invalid_argument) without stepping,
  // answering the attached bridge's datagrams with zero force and kFlagNotStepping meanwhile.
  void Idle(double seconds);

  const TickStats& stats() const;
  const std::vector<TickEvent>& events() const { return events_; }
  // Clears the statistics, the event log, the real-time schedule and the feedback history (a
  // new session: the next rendered force ramps from zero).
  void ResetStats();

 private:
  using Clock = std::chrono::steady_clock;
  void LogEvent(const char* kind, double value);
  void NoteScheduling(const RealtimeScheduling& scheduling);

  const PipeInsertionTask& task_;
  HapticLoopParams params_;
  DeviceBridge* bridge_ = nullptr;
  Eigen::Vector3d previous_feedback_ = Eigen::Vector3d::Zero();
  std::vector<double> periods_us_;
  TimingHistogram compute_us_;
  std::vector<TickEvent> events_;
  mutable TickStats stats_;
  mutable bool stats_dirty_ = false;
  std::int64_t realtime_refusals_ = 0;
  bool have_schedule_ = false;
  Clock::time_point next_slot_;
  bool have_last_tick_start_ = false;
  Clock::time_point last_tick_start_;
};

}  // namespace hapticsim
