// Real-time scheduling of a thread (realtime_thread.hpp): SCHED_FIFO when the OS allows it, a
// reported refusal (never an error) when it does not, and the scoped form restoring the policy.
#include "hapticsim/dci/realtime_thread.hpp"

#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "realtime_test_util.hpp"
#include "test_util.hpp"

namespace hapticsim {
namespace {

using testing::RealtimeAllowed;

struct Policy {
  int policy = -1;
  int priority = -1;
};

Policy CurrentPolicy() {
  Policy p;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &p.policy, &param);
  p.priority = param.sched_priority;
  return p;
}

// Runs `f` on a fresh thread (so the test's own thread is never left real-time).
template <typename F>
void OnThread(F&& f) {
  std::thread t(std::forward<F>(f));
  t.join();
}

TEST(RealtimeThread, PriorityOutsideZeroToNinetyNineIsRejectedNamingTheField) {
  testing::ExpectInvalid([] { RequireRealtimePriority("realtime_priority", -1); }, "realtime_priority");
  testing::ExpectInvalid([] { RequireRealtimePriority("realtime_priority", 100); }, "realtime_priority");
  RequireRealtimePriority("realtime_priority", 0);
  RequireRealtimePriority("realtime_priority", 99);
  testing::ExpectInvalid([] { SetCurrentThreadRealtime(100); }, "priority");
}

TEST(RealtimeThread, PriorityZeroChangesNothing) {
  OnThread([] {
    const Policy before = CurrentPolicy();
    const RealtimeScheduling r = SetCurrentThreadRealtime(0);
    EXPECT_EQ(r.requested_priority, 0);
    EXPECT_FALSE(r.applied);
    EXPECT_TRUE(r.refusal.empty());
    {
      const ScopedRealtime scoped(0);
      EXPECT_FALSE(scoped.result().applied);
      EXPECT_EQ(CurrentPolicy().policy, before.policy);
    }
    EXPECT_EQ(CurrentPolicy().policy, before.policy);
  });
}

TEST(RealtimeThread, TakesEffectWhereAllowedAndTheScopedFormRestoresThePolicy) {
  if (!RealtimeAllowed()) GTEST_SKIP() << "this process may not use SCHED_FIFO (the refusal is tested below)";
  OnThread([] {
    const Policy before = CurrentPolicy();
    ASSERT_NE(before.policy, SCHED_FIFO);
    {
      const ScopedRealtime scoped(7);
      EXPECT_TRUE(scoped.result().applied);
      EXPECT_TRUE(scoped.result().refusal.empty());
      EXPECT_EQ(CurrentPolicy().policy, SCHED_FIFO);
      EXPECT_EQ(CurrentPolicy().priority, 7);
      {
        const ScopedRealtime same(7);  // already there: applied, nothing to undo
        EXPECT_TRUE(same.result().applied);
      }
      EXPECT_EQ(CurrentPolicy().policy, SCHED_FIFO);
    }
    EXPECT_EQ(CurrentPolicy().policy, before.policy);
    EXPECT_EQ(CurrentPolicy().priority, before.priority);
    const RealtimeScheduling r = SetCurrentThreadRealtime(5);  // for good (the thread ends here)
    EXPECT_TRUE(r.applied);
    EXPECT_EQ(CurrentPolicy().policy, SCHED_FIFO);
    EXPECT_EQ(CurrentPolicy().priority, 5);
  });
}

#ifdef __linux__
TEST(RealtimeThread, ARefusalIsReportedWithTheOsMessageAndTheThreadKeepsItsPolicy) {
  OnThread([] {
    const testing::ForbidRealtime forbid;
    const Policy before = CurrentPolicy();
    const RealtimeScheduling r = SetCurrentThreadRealtime(10);
    EXPECT_EQ(r.requested_priority, 10);
    EXPECT_FALSE(r.applied);
    EXPECT_NE(r.refusal.find("SCHED_FIFO priority 10 refused"), std::string::npos) << r.refusal;
    EXPECT_NE(r.refusal.find("not permitted"), std::string::npos) << r.refusal;  // EPERM's message
    {
      const ScopedRealtime scoped(10);
      EXPECT_FALSE(scoped.result().applied);
      EXPECT_FALSE(scoped.result().refusal.empty());
    }
    EXPECT_EQ(CurrentPolicy().policy, before.policy);
  });
}
#endif

}  // namespace
}  // namespace hapticsim
