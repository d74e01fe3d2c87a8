#include "hapticsim/dci/realtime_thread.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <stdexcept>

namespace hapticsim {
namespace {

std::string Refusal(int priority, int error) {
  return "SCHED_FIFO priority " + std::to_string(priority) + " refused: " + std::strerror(error);
}

}  // namespace

void RequireRealtimePriority(const char* field, int priority) {
  if (priority < 0 || priority > kMaxRealtimePriority) {
    throw std::invalid_argument(std::string(field) + ": must be in [0, " + std::to_string(kMaxRealtimePriority) +
                                "] (0 = normal scheduling), got " + std::to_string(priority));
  }
}

RealtimeScheduling SetCurrentThreadRealtime(int priority) {
  RequireRealtimePriority("priority", priority);
  RealtimeScheduling r;
  r.requested_priority = priority;
  if (priority == 0) return r;
  sched_param param{};
  param.sched_priority = priority;
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (error == 0) {
    r.applied = true;
  } else {
    r.refusal = Refusal(priority, error);
  }
  return r;
}

ScopedRealtime::ScopedRealtime(int priority) {
  RequireRealtimePriority("priority", priority);
  result_.requested_priority = priority;
  if (priority == 0) return;
  sched_param old{};
  int error = pthread_getschedparam(pthread_self(), &old_policy_, &old);
  if (error == 0) {
    old_priority_ = old.sched_priority;
    if (old_policy_ == SCHED_FIFO && old_priority_ == priority) {  // already there: nothing to undo
      result_.applied = true;
      return;
    }
    sched_param param{};
    param.sched_priority = priority;
    error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  }
  if (error == 0) {
    result_.applied = true;
    restore_ = true;
  } else {
    result_.refusal = Refusal(priority, error);
  }
}

ScopedRealtime::~ScopedRealtime() {
  if (!restore_) return;
  sched_param old{};
  old.sched_priority = old_priority_;
  pthread_setschedparam(pthread_self(), old_policy_, &old);  // lowering one's own priority is always allowed
}

}  // namespace hapticsim
