#include "hapticsim/dci/haptic_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "hapticsim/common/checks.hpp"

namespace hapticsim {
namespace {

using Clock = std::chrono::steady_clock;

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

double Microseconds(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

// Percentile q in [0, 1] of a sorted sample: the smallest value with at least q of the sample at or
// below it (nearest rank).
double NearestRank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double rank = std::ceil(q * static_cast<double>(sorted.size()));
  const size_t index = static_cast<size_t>(std::max(1.0, rank)) - 1;
  return sorted[std::min(index, sorted.size() - 1)];
}

}  // namespace

void HapticLoopParams::Validate() const {
  RequirePositive("feedback_limit_n", feedback_limit_n);
  RequirePositive("feedback_rate_limit_n_per_tick", feedback_rate_limit_n_per_tick);
  RequirePositive("tick_budget_s", tick_budget_s);
  RequireRealtimePriority("realtime_priority", realtime_priority);
}

Eigen::Vector3d SafeFeedback(const Eigen::Vector3d& raw_force_n, const Eigen::Vector3d& previous_rendered_n,
                             const HapticLoopParams& params, FeedbackFlags* flags) {
  FeedbackFlags f;
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  if (!raw_force_n.allFinite()) {
    f.non_finite = true;  // zero at once: removing force is always safe
  } else {
    Eigen::Vector3d target = raw_force_n;
    const double norm = target.norm();
    if (norm > params.feedback_limit_n) {
      target *= params.feedback_limit_n / norm;
      f.clamped = true;
    }
    // A non-finite previous value (never produced here) is treated as zero.
    const Eigen::Vector3d previous = previous_rendered_n.allFinite() ? previous_rendered_n : Eigen::Vector3d::Zero();
    const Eigen::Vector3d change = target - previous;
    const double change_norm = change.norm();
    if (change_norm > params.feedback_rate_limit_n_per_tick) {
      target = previous + change * (params.feedback_rate_limit_n_per_tick / change_norm);
      f.rate_limited = true;
    }
    out = target;
  }
  if (flags != nullptr) *flags = f;
  return out;
}

HapticLoop::HapticLoop(const PipeInsertionTask& task, const HapticLoopParams& params) : task_(task), params_(params) {
  params_.Validate();
}

void HapticLoop::LogEvent(const char* kind, double value) {
  if (events_.size() < kMaxLoggedEvents) events_.push_back(TickEvent{stats_.ticks, kind, value});
}

void HapticLoop::NoteScheduling(const RealtimeScheduling& scheduling) {
  if (scheduling.requested_priority == 0) return;
  if (!scheduling.applied && realtime_refusals_++ == 0) stats_.realtime_priority_refusal = scheduling.refusal;
  stats_.realtime_priority_applied = realtime_refusals_ == 0;
}

void HapticLoop::ResetStats() {
  previous_feedback_.setZero();
  periods_us_.clear();
  compute_us_.Clear();
  events_.clear();
  stats_ = TickStats();
  stats_dirty_ = false;
  realtime_refusals_ = 0;
  have_schedule_ = false;
  have_last_tick_start_ = false;
}

const TickStats& HapticLoop::stats() const {
  if (stats_dirty_) {
    std::vector<double> sorted = periods_us_;
    std::sort(sorted.begin(), sorted.end());
    stats_.periods = static_cast<std::int64_t>(sorted.size());
    stats_.median_period_us = NearestRank(sorted, 0.5);
    stats_.p99_period_us = NearestRank(sorted, 0.99);
    stats_.max_period_us = sorted.empty() ? 0.0 : sorted.back();
    stats_.compute_samples = compute_us_.count();
    stats_.median_compute_us = compute_us_.Percentile(0.5);
    stats_.p99_compute_us = compute_us_.Percentile(0.99);
    stats_dirty_ = false;
  }
  return stats_;
}

void HapticLoop::Idle(double seconds) {
  RequireNonNegative("seconds", seconds);
  const Clock::time_point until = Clock::now() + Seconds(seconds);
  if (bridge_ != nullptr) bridge_->SetReply(Eigen::Vector3d::Zero(), DeviceBridge::kFlagNotStepping);
  if (bridge_ == nullptr || bridge_->receiver_running()) {  // nothing for this thread to answer
    std::this_thread::sleep_until(until);
    return;
  }
  const ScopedRealtime scheduling(params_.realtime ? params_.realtime_priority : 0);
  NoteScheduling(scheduling.result());
  bridge_->ServiceUntil(until);
}

void HapticLoop::Step(TaskState& state, const double* action, double* obs, StepResult* result,
                      Eigen::Matrix<double, Eigen::Dynamic, 3>* feedback_per_tick) {
  // Let the task reject bad calls before any waiting or bookkeeping.
  if (action == nullptr || obs == nullptr || state.done ||
      !Eigen::Vector3d(action[0], action[1], action[2]).allFinite()) {
    task_.Step(state, action, obs, result);
    return;
  }
  const int n = task_.params().decision_period_ticks;
  const bool realtime = params_.realtime;
  const Clock::duration dt = Seconds(task_.params().dynamics.dt_s);
  const Clock::duration budget = Seconds(params_.tick_budget_s);

  std::vector<Eigen::Vector3d> rendered;
  rendered.reserve(static_cast<size_t>(n));
  Clock::time_point slot_start;
  Clock::time_point tick_start;
  DeviceBridge* const bridge = bridge_;
  const ScopedRealtime scheduling(realtime ? params_.realtime_priority : 0);
  NoteScheduling(scheduling.result());
  if (bridge != nullptr) bridge->SetReply(previous_feedback_, 0);
  auto start_tick = [&](Clock::time_point at) {
    if (bridge != nullptr) {
      bridge->ServiceUntil(at);  // answers the device while waiting for the slot
    } else {
      std::this_thread::sleep_until(at);
    }
    tick_start = Clock::now();
    if (have_last_tick_start_) periods_us_.push_back(Microseconds(tick_start - last_tick_start_));
    last_tick_start_ = tick_start;
    have_last_tick_start_ = true;
  };
  if (realtime) {
    const Clock::time_point now = Clock::now();
    slot_start = (have_schedule_ && now - next_slot_ < dt) ? next_slot_ : now;
    start_tick(slot_start);
  }

  int ticks_run = 0;
  auto hook = [&](int k, const HandleTickOutput& out) {
    const Clock::time_point computed = realtime ? Clock::now() : Clock::time_point();
    ticks_run = k + 1;
    FeedbackFlags flags;
    Eigen::Vector3d force = SafeFeedback(out.contact_force_n, previous_feedback_, params_, &flags);
    if (flags.non_finite) {
      ++stats_.non_finite_events;
      LogEvent("non_finite", 0.0);
    }
    stats_.clamped_ticks += flags.clamped ? 1 : 0;
    stats_.rate_limited_ticks += flags.rate_limited ? 1 : 0;
    if (realtime) {
      const double compute_us = Microseconds(computed - tick_start);
      stats_.max_compute_us = std::max(stats_.max_compute_us, compute_us);
      compute_us_.Add(compute_us);
      if (computed - tick_start > budget) {
        force.setZero();
        ++stats_.overruns;
        LogEvent("overrun", compute_us);
      }
    }
    previous_feedback_ = force;
    rendered.push_back(force);
    if (bridge != nullptr) {
      bridge->SetReply(force, 0);
      if (!realtime) bridge->ServiceUntil(Clock::now());
    }
    ++stats_.ticks;
    // The task stops after a pad-contact tick; otherwise wait for the next tick's slot.
    if (realtime && !out.pad_contact && k + 1 < n) start_tick(slot_start + (k + 1) * dt);
  };
  stats_dirty_ = true;
  task_.Step(state, action, obs, result, hook);
  if (realtime) {
    next_slot_ = slot_start + ticks_run * dt;
    have_schedule_ = true;
  }
  if (bridge != nullptr) bridge->ServiceUntil(Clock::now());  // what came during the last tick
  if (feedback_per_tick != nullptr) {
    feedback_per_tick->resize(static_cast<Eigen::Index>(rendered.size()), 3);
    for (size_t i = 0; i < rendered.size(); ++i) feedback_per_tick->row(static_cast<Eigen::Index>(i)) = rendered[i];
  }
}

}  // namespace hapticsim
