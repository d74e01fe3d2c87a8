// Real-time scheduling for the threads of the person-in-the-loop path: the haptic loop's thread
// (while it steps or idles) and the device bridge's receive thread. A haptic application runs these
// at SCHED_FIFO so that a browser, a device driver process or a build on the same cores cannot
// preempt a 1 kHz tick or delay a force reply: a FIFO thread runs as soon as it is runnable and
// keeps its CPU until it blocks (Linux still reserves 1 - sched_rt_runtime_us / sched_rt_period_us of
// every CPU, 5 % by default, for the other threads, so a runaway FIFO thread cannot lock the machine).
//
// Priority 0 means normal scheduling (nothing is changed); 1..99 asks for SCHED_FIFO at that
// priority. The OS may refuse (no CAP_SYS_NICE and RLIMIT_RTPRIO too low, a container without the
// right, a non-POSIX system): that is never an error here; the refusal is reported (the OS's message)
// and the thread keeps running at normal priority.
#pragma once

#include <string>

namespace hapticsim {

constexpr int kMaxRealtimePriority = 99;  // SCHED_FIFO's range on Linux is 1..99

// What became of a request for real-time scheduling.
struct RealtimeScheduling {
  int requested_priority = 0;  // 0 = normal scheduling requested
  bool applied = false;        // the thread ran at SCHED_FIFO requested_priority
  std::string refusal;         // why not, when requested and refused (empty otherwise)
};

// Throws std::invalid_argument naming `field` unless 0 <= priority <= kMaxRealtimePriority.
void RequireRealtimePriority(const char* field, int priority);

// Switches the calling thread to SCHED_FIFO at `priority` (1..99) for good; 0 changes nothing.
RealtimeScheduling SetCurrentThreadRealtime(int priority);

// Runs the calling thread at SCHED_FIFO `priority` for the guard's scope, then restores the policy and
// priority it had (so a caller's thread, e.g. Python's, is real-time only inside the haptic loop).
// Priority 0 changes nothing.
class ScopedRealtime {
 public:
  explicit ScopedRealtime(int priority);
  ~ScopedRealtime();
  ScopedRealtime(const ScopedRealtime&) = delete;
  ScopedRealtime& operator=(const ScopedRealtime&) = delete;

  const RealtimeScheduling& result() const { return result_; }

 private:
  RealtimeScheduling result_;
  bool restore_ = false;
  int old_policy_ = 0;
  int old_priority_ = 0;
};

}  // namespace hapticsim
