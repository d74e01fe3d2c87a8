// Test helpers for real-time scheduling: whether this process may use SCHED_FIFO, and a way to make
// one thread unable to (so a refusal is tested deterministically, even as root).
#pragma once

#include <pthread.h>
#include <sched.h>
#ifdef __linux__
#include <linux/capability.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include <thread>

#include "hapticsim/dci/realtime_thread.hpp"

namespace hapticsim::testing {

// The calling thread's scheduling policy (SCHED_OTHER, SCHED_FIFO, ...).
inline int CurrentPolicy() {
  int policy = -1;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &policy, &param);
  return policy;
}

// Whether this process may use SCHED_FIFO at all (root, CAP_SYS_NICE or RLIMIT_RTPRIO), probed on a
// scratch thread.
inline bool RealtimeAllowed() {
  bool allowed = false;
  std::thread probe([&] { allowed = SetCurrentThreadRealtime(1).applied; });
  probe.join();
  return allowed;
}

#ifdef __linux__
// While alive, the constructing thread cannot use SCHED_FIFO: CAP_SYS_NICE is dropped from its
// effective set (capabilities are per thread on Linux; it is not restored, so use a thread of its
// own) and RLIMIT_RTPRIO's soft limit is 0 for the process (restored by the destructor).
class ForbidRealtime {
 public:
  ForbidRealtime() {
    __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct data[2] = {};
    if (syscall(SYS_capget, &header, data) == 0) {
      data[CAP_TO_INDEX(CAP_SYS_NICE)].effective &= ~CAP_TO_MASK(CAP_SYS_NICE);
      syscall(SYS_capset, &header, data);
    }
    rlimit limit{};
    getrlimit(RLIMIT_RTPRIO, &limit);
    old_soft_ = limit.rlim_cur;
    limit.rlim_cur = 0;
    setrlimit(RLIMIT_RTPRIO, &limit);
  }
  ~ForbidRealtime() {
    rlimit limit{};
    getrlimit(RLIMIT_RTPRIO, &limit);
    limit.rlim_cur = old_soft_;
    setrlimit(RLIMIT_RTPRIO, &limit);
  }
  ForbidRealtime(const ForbidRealtime&) = delete;
  ForbidRealtime& operator=(const ForbidRealtime&) = delete;

 private:
  rlim_t old_soft_ = 0;
};
#endif

}  // namespace hapticsim::testing
