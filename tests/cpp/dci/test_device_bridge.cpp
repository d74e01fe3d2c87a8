// The device bridge's simulation side (issue 12, section 3): the datagram layout, the safety rules
// (malformed, out of range, stale, the watchdog), the receive thread answering at once with the
// newest rendered force, and the haptic loop's thread answering a device without one.
#include "hapticsim/dci/device_bridge.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sched.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/time.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <thread>
#include <vector>

#include "hapticsim/dci/haptic_loop.hpp"
#include "realtime_test_util.hpp"
#include "test_util.hpp"

namespace hapticsim {
namespace {

using Clock = DeviceBridge::Clock;

std::uint64_t NowNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count());
}

void Put(std::vector<unsigned char>& b, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.push_back(static_cast<unsigned char>((v >> (8 * i)) & 0xFF));
}

void PutF64(std::vector<unsigned char>& b, double d) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  Put(b, bits, 8);
}

// A STATE datagram, layout version 1 (written out here independently of the bridge's encoder).
std::vector<unsigned char> State(std::uint32_t seq, std::uint64_t send_ns, const Eigen::Vector3d& p,
                                 const Eigen::Vector3d& v, std::uint32_t buttons = 1, std::uint16_t version = 1) {
  std::vector<unsigned char> b = {'H', 'S', 'B', 'R'};
  Put(b, version, 2);
  Put(b, 1, 2);
  Put(b, seq, 4);
  Put(b, send_ns, 8);
  for (int i = 0; i < 3; ++i) PutF64(b, p[i]);
  for (int i = 0; i < 3; ++i) PutF64(b, v[i]);
  Put(b, buttons, 4);
  return b;
}

struct Reply {
  std::uint32_t seq = 0, echo_seq = 0, flags = 0;
  std::uint64_t echo_time_ns = 0;
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
};

std::uint64_t Get(const unsigned char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// The device side: a UDP socket talking to the bridge on loopback.
class Device {
 public:
  explicit Device(int port) {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
    timeval tv{1, 0};  // replies come within the bridge's service call: 1 s is a generous bound
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~Device() { close(fd_); }
  void Send(const std::vector<unsigned char>& b) {
    sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }
  // The next reply, or false after the timeout.
  bool Receive(Reply* r) {
    unsigned char d[128];
    const ssize_t n = recv(fd_, d, sizeof d, 0);
    if (n != DeviceBridge::kForceBytes || std::memcmp(d, "HSBR", 4) != 0 || Get(d + 4, 2) != 1 || Get(d + 6, 2) != 2) {
      return false;
    }
    r->seq = static_cast<std::uint32_t>(Get(d + 8, 4));
    r->echo_seq = static_cast<std::uint32_t>(Get(d + 12, 4));
    r->echo_time_ns = Get(d + 16, 8);
    for (int i = 0; i < 3; ++i) {
      const std::uint64_t bits = Get(d + 24 + 8 * i, 8);
      std::memcpy(&r->force_n[i], &bits, 8);
    }
    r->flags = static_cast<std::uint32_t>(Get(d + 48, 4));
    return true;
  }
  void SetTimeout(int ms) {
    timeval tv{0, ms * 1000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }

 private:
  int fd_ = -1;
  sockaddr_in to_{};
};

DeviceBridgeParams AnyPort() {
  DeviceBridgeParams p;
  p.port = 0;
  return p;
}

// Datagrams sent on loopback are waiting before this runs; shorter than the 10 ms watchdog.
void ServiceBriefly(DeviceBridge& bridge) { bridge.ServiceUntil(Clock::now() + std::chrono::milliseconds(3)); }

TEST(DeviceBridgeParams, ValidateNamesTheField) {
  DeviceBridgeParams p;
  p.host = "not-an-address";
  testing::ExpectInvalid([&] { p.Validate(); }, "host");
  p = DeviceBridgeParams();
  p.port = 70000;
  testing::ExpectInvalid([&] { p.Validate(); }, "port");
  p = DeviceBridgeParams();
  p.watchdog_s = 0.0;
  testing::ExpectInvalid([&] { p.Validate(); }, "watchdog_s");
  p = DeviceBridgeParams();
  p.max_age_s = std::numeric_limits<double>::quiet_NaN();
  testing::ExpectInvalid([&] { p.Validate(); }, "max_age_s");
}

TEST(DeviceBridge, AnswersAValidStateWithTheReplyForceEchoingSeqAndTime) {
  DeviceBridgeParams params = AnyPort();
  params.watchdog_s = 1.0;  // no trip while this (possibly loaded) test reads the input
  DeviceBridge bridge(params);
  ASSERT_GT(bridge.port(), 0);
  EXPECT_TRUE(bridge.Input().watchdog_tripped);  // no device yet
  EXPECT_TRUE(std::isinf(bridge.Input().age_s));
  bridge.SetReply(Eigen::Vector3d(1.5, -2.0, 0.25), 0);
  Device device(bridge.port());
  device.Send(State(7, 123456789, Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(0.01, 0.0, 0.0), 5));
  ServiceBriefly(bridge);
  Reply r;
  ASSERT_TRUE(device.Receive(&r));
  EXPECT_EQ(r.seq, 1u);
  EXPECT_EQ(r.echo_seq, 7u);
  EXPECT_EQ(r.echo_time_ns, 123456789u);
  EXPECT_EQ(r.force_n, Eigen::Vector3d(1.5, -2.0, 0.25));
  EXPECT_EQ(r.flags, DeviceBridge::kFlagWatchdog);  // the first datagram after a silence
  const DeviceInput in = bridge.Input();
  EXPECT_EQ(in.accepted, 1);
  EXPECT_EQ(in.seq, 7u);
  EXPECT_EQ(in.position_m, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_EQ(in.velocity_m_per_s, Eigen::Vector3d(0.01, 0.0, 0.0));
  EXPECT_EQ(in.buttons, 5u);
  EXPECT_FALSE(in.watchdog_tripped);
  EXPECT_EQ(bridge.counters().replies, 1);
}

TEST(DeviceBridge, DropsMalformedAndOutOfRangeAndIgnoresStaleDatagrams) {
  DeviceBridge bridge(AnyPort());
  Device device(bridge.port());
  device.SetTimeout(50);
  const Eigen::Vector3d p(0.1, 0.0, 0.0), zero = Eigen::Vector3d::Zero();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<unsigned char> good = State(1, NowNs(), p, zero);
  device.Send({});                                                        // empty
  device.Send(std::vector<unsigned char>(good.begin(), good.end() - 1));  // 71 bytes
  std::vector<unsigned char> bad_magic = good;
  bad_magic[0] = 'X';
  device.Send(bad_magic);
  device.Send(State(1, NowNs(), p, zero, 1, 2));                       // version 2
  device.Send(State(2, NowNs(), Eigen::Vector3d(nan, 0, 0), zero));    // non-finite
  device.Send(State(3, NowNs(), p, Eigen::Vector3d(0, INFINITY, 0)));  // non-finite
  device.Send(State(4, NowNs(), Eigen::Vector3d(50, 0, 0), zero));     // beyond 10 m
  device.Send(State(5, NowNs(), p, Eigen::Vector3d(20, 0, 0)));        // faster than 10 m/s
  ServiceBriefly(bridge);
  BridgeCounters c = bridge.counters();
  EXPECT_EQ(c.received, 8);
  EXPECT_EQ(c.malformed, 6);
  EXPECT_EQ(c.out_of_range, 2);
  EXPECT_EQ(c.accepted, 0);
  EXPECT_EQ(c.replies, 0);
  Reply r;
  EXPECT_FALSE(device.Receive(&r));  // nothing answered

  device.Send(State(10, NowNs(), p, zero));
  device.Send(State(10, NowNs(), p, zero));               // duplicate
  device.Send(State(9, NowNs(), p, zero));                // reordered
  device.Send(State(11, NowNs() - 50'000'000, p, zero));  // 50 ms late
  device.Send(State(12, NowNs(), p, zero));
  ServiceBriefly(bridge);
  c = bridge.counters();
  EXPECT_EQ(c.accepted, 2);
  EXPECT_EQ(c.stale, 3);
  ASSERT_TRUE(device.Receive(&r));
  EXPECT_EQ(r.echo_seq, 10u);
  ASSERT_TRUE(device.Receive(&r));
  EXPECT_EQ(r.echo_seq, 12u);
  EXPECT_EQ(r.flags, DeviceBridge::kFlagNotStepping);  // no loop has set a reply: zero force, not stepping
  EXPECT_TRUE(r.force_n.isZero(0.0));
  EXPECT_FALSE(device.Receive(&r));
}

TEST(DeviceBridge, SeqWrapsAroundAtTwoToTheThirtyTwo) {
  DeviceBridge bridge(AnyPort());
  Device device(bridge.port());
  const Eigen::Vector3d p(0.1, 0.0, 0.0), zero = Eigen::Vector3d::Zero();
  device.Send(State(0xFFFFFFFFu, NowNs(), p, zero));
  device.Send(State(0u, NowNs(), p, zero));  // newer, after the wrap
  ServiceBriefly(bridge);
  EXPECT_EQ(bridge.counters().accepted, 2);
  EXPECT_EQ(bridge.counters().stale, 0);
}

TEST(DeviceBridge, WatchdogTripsAfterTheSilenceAndIsReadExactly) {
  DeviceBridgeParams params = AnyPort();
  params.watchdog_s = 0.050;  // long enough not to trip between the two calls below on a loaded machine
  DeviceBridge bridge(params);
  Device device(bridge.port());
  device.Send(State(1, NowNs(), Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d::Zero()));
  bridge.ServiceUntil(Clock::now() + std::chrono::milliseconds(2));
  ASSERT_EQ(bridge.counters().accepted, 1);
  EXPECT_FALSE(bridge.Input().watchdog_tripped);
  EXPECT_EQ(bridge.counters().watchdog_trips, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(120));  // nobody services: Input() still sees it
  const DeviceInput in = bridge.Input();
  EXPECT_TRUE(in.watchdog_tripped);
  EXPECT_GT(in.last_trip_silence_s, 0.050);
  EXPECT_GE(in.age_s, in.last_trip_silence_s);
  EXPECT_EQ(bridge.counters().watchdog_trips, 1);
  EXPECT_TRUE(bridge.Input().watchdog_tripped);
  EXPECT_EQ(bridge.counters().watchdog_trips, 1);  // counted once per silence
  Reply r;
  ASSERT_TRUE(device.Receive(&r));  // the first reply
  device.Send(State(2, NowNs(), Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d::Zero()));
  ServiceBriefly(bridge);
  ASSERT_TRUE(device.Receive(&r));
  EXPECT_EQ(r.flags & DeviceBridge::kFlagWatchdog, DeviceBridge::kFlagWatchdog);  // back after a trip
  EXPECT_FALSE(bridge.Input().watchdog_tripped);
}

TEST(DeviceBridge, OneDeviceAtATimeAndARestartedDriverIsAcceptedAfterTheWatchdog) {
  DeviceBridgeParams params = AnyPort();
  params.watchdog_s = 0.050;
  DeviceBridge bridge(params);
  const Eigen::Vector3d p(0.1, 0, 0), zero = Eigen::Vector3d::Zero();
  {
    Device device(bridge.port());
    for (std::uint32_t seq = 1; seq <= 5; ++seq) device.Send(State(seq, NowNs(), p, zero));
    ServiceBriefly(bridge);
    ASSERT_EQ(bridge.counters().accepted, 5);
    Device intruder(bridge.port());  // another address while the device is live
    intruder.Send(State(100, NowNs(), Eigen::Vector3d(0.5, 0, 0), zero));
    ServiceBriefly(bridge);
    EXPECT_EQ(bridge.counters().accepted, 5);
    EXPECT_EQ(bridge.counters().stale, 1);
    EXPECT_EQ(bridge.Input().position_m, p);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(120));  // the device is gone: the watchdog trips
  ASSERT_TRUE(bridge.Input().watchdog_tripped);
  Device restarted(bridge.port());  // a new socket, counting from 1 again
  restarted.Send(State(1, NowNs(), Eigen::Vector3d(0.2, 0, 0), zero));
  restarted.Send(State(2, NowNs(), Eigen::Vector3d(0.3, 0, 0), zero));
  ServiceBriefly(bridge);
  EXPECT_EQ(bridge.counters().accepted, 7);
  EXPECT_EQ(bridge.Input().seq, 2u);
  EXPECT_EQ(bridge.Input().position_m, Eigen::Vector3d(0.3, 0, 0));
}

TEST(DeviceBridge, TheReceiveThreadAnswersEachDatagramAtOnceWithTheLatestReply) {
  DeviceBridgeParams params = AnyPort();
  params.max_age_s = 1.0;  // a receive thread preempted on a loaded machine reads late: not stale here
  params.watchdog_s = 1.0;
  DeviceBridge bridge(params);
  EXPECT_FALSE(bridge.receiver_running());
  bridge.StartReceiver();
  bridge.StartReceiver();  // idempotent
  EXPECT_TRUE(bridge.receiver_running());
  const RealtimeScheduling s = bridge.receiver_scheduling();
  EXPECT_EQ(s.requested_priority, 0);  // normal scheduling asked: nothing applied, nothing refused
  EXPECT_FALSE(s.applied);
  EXPECT_TRUE(s.refusal.empty());
  Device device(bridge.port());
  device.SetTimeout(500);
  const Eigen::Vector3d p(0.1, 0, 0), zero = Eigen::Vector3d::Zero();
  Reply r;
  // Nobody services: the receive thread answers, each time with the reply set last.
  for (std::uint32_t seq = 1; seq <= 20; ++seq) {
    const Eigen::Vector3d force(0.5 * seq, -1.0, 2.0);
    bridge.SetReply(force, 0);
    device.Send(State(seq, NowNs(), p, zero));
    ASSERT_TRUE(device.Receive(&r)) << seq;
    EXPECT_EQ(r.echo_seq, seq);
    EXPECT_EQ(r.force_n, force);
    EXPECT_EQ(r.flags, seq == 1 ? DeviceBridge::kFlagWatchdog : 0u);
  }
  bridge.SetReply(zero, DeviceBridge::kFlagNotStepping);
  device.Send(State(21, NowNs(), p, zero));
  ASSERT_TRUE(device.Receive(&r));
  EXPECT_EQ(r.flags, DeviceBridge::kFlagNotStepping);
  EXPECT_TRUE(r.force_n.isZero(0.0));
  // ServiceUntil only waits while the receive thread owns the socket.
  const auto t0 = Clock::now();
  bridge.ServiceUntil(t0 + std::chrono::milliseconds(3));
  EXPECT_GE(Clock::now() - t0, std::chrono::milliseconds(3));
  const BridgeCounters c = bridge.counters();
  EXPECT_EQ(c.accepted, 21);
  EXPECT_EQ(c.replies, 21);
  EXPECT_EQ(c.answer_samples, 21);
  // The safety rules hold on the receive thread too: a malformed datagram is counted, not answered.
  device.Send({'H', 'S', 'B', 'R'});
  device.SetTimeout(50);
  EXPECT_FALSE(device.Receive(&r));
  EXPECT_EQ(bridge.counters().malformed, 1);
  bridge.Close();  // wakes and joins the receive thread
  EXPECT_FALSE(bridge.receiver_running());
  bridge.StartReceiver();  // not after Close
  EXPECT_FALSE(bridge.receiver_running());
}

TEST(DeviceBridge, TheReceiveThreadRunsAtTheRealtimePriorityOrReportsTheRefusal) {
  DeviceBridgeParams params = AnyPort();
  params.realtime_priority = 11;
  DeviceBridge bridge(params);
  bridge.StartReceiver();
  const RealtimeScheduling s = bridge.receiver_scheduling();
  EXPECT_EQ(s.requested_priority, 11);
  // Whether the OS allows SCHED_FIFO here decides which; either way the bridge answers.
  const bool allowed = testing::RealtimeAllowed();
  EXPECT_EQ(s.applied, allowed) << s.refusal;
  EXPECT_EQ(s.refusal.empty(), allowed) << s.refusal;
  Device device(bridge.port());
  device.SetTimeout(500);
  device.Send(State(1, NowNs(), Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d::Zero()));
  Reply r;
  EXPECT_TRUE(device.Receive(&r));
  DeviceBridgeParams bad = AnyPort();
  bad.realtime_priority = 100;
  testing::ExpectInvalid([&] { bad.Validate(); }, "realtime_priority");
}

TEST(DeviceBridge, ClosedBridgeOnlyWaits) {
  DeviceBridge bridge(AnyPort());
  bridge.Close();
  bridge.Close();
  const auto t0 = Clock::now();
  bridge.ServiceUntil(t0 + std::chrono::milliseconds(3));
  EXPECT_GE(Clock::now() - t0, std::chrono::milliseconds(3));
}

class HapticLoopBridgeTest : public ::testing::Test {
 protected:
  // A bridge on any port that a device thread preempted on a loaded machine does not make stale or trip.
  static DeviceBridgeParams LenientParams() {
    DeviceBridgeParams bp = AnyPort();
    bp.max_age_s = 1.0;
    bp.watchdog_s = 1.0;
    return bp;
  }

  // The task reset with the tip in front of the rim, where a push along +x reaches it within 15 steps.
  void ResetInFrontOfTheRim(TaskState& s, std::vector<double>& obs) {
    obs.assign(task_.obs_dim(), 0.0);
    StartState start;
    start.inner_tip_position_m = Eigen::Vector3d(-0.01, 0.08, 0.0);
    task_.Reset(s, start, obs.data());
  }

  PipeScene scene_;
  PipeInsertionTask task_{scene_};
};

// A device on its own thread sending the same state every `period` and keeping every reply, until Stop();
// `each` runs after every exchange (on the device's thread).
class PushingDevice {
 public:
  PushingDevice(int port, std::chrono::microseconds period, std::function<void()> each = {})
      : thread_([this, port, period, each = std::move(each)] {
          Device device(port);
          device.SetTimeout(100);
          std::uint32_t seq = 0;
          while (!done_.load()) {
            device.Send(State(++seq, NowNs(), Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d::Zero()));
            Reply r;
            if (device.Receive(&r)) replies_.push_back(r);
            if (each) each();
            std::this_thread::sleep_for(period);
          }
        }) {}
  ~PushingDevice() { Stop(); }

  const std::vector<Reply>& Stop() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
    return replies_;
  }

 private:
  std::atomic<bool> done_{false};
  std::vector<Reply> replies_;
  std::thread thread_;
};

// The loop's thread answers each datagram while it waits for the tick slots, with the force of the
// newest computed tick: a device pushing the pipe onto the rim feels the rendered contact force.
TEST_F(HapticLoopBridgeTest, TheLoopThreadAnswersTheDeviceWithEachTicksRenderedForce) {
  HapticLoopParams lp;
  lp.realtime = true;
  HapticLoop loop(task_, lp);
  DeviceBridge bridge(LenientParams());
  loop.AttachBridge(&bridge);
  EXPECT_EQ(loop.bridge(), &bridge);
  TaskState s;
  std::vector<double> obs;
  ResetInFrontOfTheRim(s, obs);

  PushingDevice device(bridge.port(), std::chrono::microseconds(500));
  const double push[3] = {1.0, 0.0, 0.0};
  Eigen::Matrix<double, Eigen::Dynamic, 3> feedback;
  double peak = 0.0;
  for (int i = 0; i < 15 && !s.done; ++i) {
    StepResult r;
    loop.Step(s, push, obs.data(), &r, &feedback);
    for (Eigen::Index k = 0; k < feedback.rows(); ++k) peak = std::max(peak, feedback.row(k).norm());
  }
  loop.Idle(0.2);  // still answered between steps, with zero force
  const std::vector<Reply>& replies = device.Stop();
  ASSERT_GT(peak, 1.0) << "the push should reach the rim";
  ASSERT_GE(replies.size(), 20u);
  double peak_replied = 0.0;
  for (const Reply& r : replies) {
    EXPECT_LE(r.force_n.norm(), lp.feedback_limit_n + 1e-9);  // the safe feedback, never the raw force
    peak_replied = std::max(peak_replied, r.force_n.norm());
  }
  EXPECT_GT(peak_replied, 0.5 * peak);
  // The replies sent while idling (at the end) say so and carry zero force.
  const auto idle = std::find_if(replies.begin(), replies.end(),
                                 [](const Reply& r) { return (r.flags & DeviceBridge::kFlagNotStepping) != 0; });
  ASSERT_NE(idle, replies.end());
  for (auto it = idle; it != replies.end(); ++it) {
    EXPECT_NE(it->flags & DeviceBridge::kFlagNotStepping, 0u);
    EXPECT_TRUE(it->force_n.isZero(0.0));
  }
  const BridgeCounters c = bridge.counters();
  EXPECT_EQ(c.replies, c.accepted);
  EXPECT_EQ(c.answer_samples, c.replies);  // every reply is timed from its datagram's arrival
  EXPECT_GT(c.median_answer_us, 0.0);
  EXPECT_LE(c.median_answer_us, c.p99_answer_us);
  EXPECT_LE(c.p99_answer_us, c.max_answer_us);
  bridge.ResetAnswerTimes();
  EXPECT_EQ(bridge.counters().answer_samples, 0);
  EXPECT_EQ(bridge.counters().replies, c.replies);  // the counters stay
  loop.AttachBridge(nullptr);
  EXPECT_EQ(loop.bridge(), nullptr);
}

// With a receive thread every datagram is answered at once, while the loop computes or waits, with
// exactly the force the loop rendered on its newest tick; the loop's thread runs at SCHED_FIFO
// realtime_priority inside Step (where the OS allows it) and at its own policy outside.
TEST_F(HapticLoopBridgeTest, TheReceiveThreadAnswersWithTheNewestRenderedForceAndTheLoopRunsAtItsPriority) {
  const bool allowed = testing::RealtimeAllowed();
  HapticLoopParams lp;
  lp.realtime = true;
  lp.realtime_priority = 12;
  HapticLoop loop(task_, lp);
  DeviceBridgeParams bp = LenientParams();
  bp.realtime_priority = 13;
  DeviceBridge bridge(bp);
  bridge.StartReceiver();
  EXPECT_EQ(bridge.receiver_scheduling().applied, allowed);
  loop.AttachBridge(&bridge);
  TaskState s;
  std::vector<double> obs;
  ResetInFrontOfTheRim(s, obs);

  const int policy_before = testing::CurrentPolicy();
  std::atomic<bool> saw_fifo{false};
#ifdef __linux__
  const auto loop_tid = static_cast<pid_t>(syscall(SYS_gettid));
  // The loop's thread, seen from the device's thread: SCHED_FIFO while it is mid-step.
  PushingDevice device(bridge.port(), std::chrono::microseconds(300),
                       [&] { saw_fifo = saw_fifo || sched_getscheduler(loop_tid) == SCHED_FIFO; });
#else
  PushingDevice device(bridge.port(), std::chrono::microseconds(300));
#endif
  const double push[3] = {1.0, 0.0, 0.0};
  Eigen::Matrix<double, Eigen::Dynamic, 3> feedback;
  std::vector<Eigen::Vector3d> rendered = {Eigen::Vector3d::Zero()};  // before the first tick
  for (int i = 0; i < 15 && !s.done; ++i) {
    StepResult r;
    loop.Step(s, push, obs.data(), &r, &feedback);
    for (Eigen::Index k = 0; k < feedback.rows(); ++k) rendered.push_back(feedback.row(k).transpose());
    EXPECT_EQ(testing::CurrentPolicy(), policy_before);  // restored after every step
  }
  loop.Idle(0.05);  // the receive thread answers zero force meanwhile
  const std::vector<Reply>& replies = device.Stop();
  EXPECT_EQ(loop.stats().realtime_priority_applied, allowed) << loop.stats().realtime_priority_refusal;
  EXPECT_EQ(loop.stats().realtime_priority_refusal.empty(), allowed);
#ifdef __linux__
  EXPECT_EQ(saw_fifo.load(), allowed);
#endif
  ASSERT_GE(replies.size(), 20u);
  int stepping = 0, nonzero = 0;
  for (const Reply& r : replies) {
    if ((r.flags & DeviceBridge::kFlagNotStepping) != 0) {
      EXPECT_TRUE(r.force_n.isZero(0.0));
      continue;
    }
    ++stepping;
    nonzero += r.force_n.isZero(0.0) ? 0 : 1;
    // Bit for bit one of the forces the loop rendered (the newest at the reply's time).
    EXPECT_NE(std::find(rendered.begin(), rendered.end(), r.force_n), rendered.end()) << r.force_n.transpose();
  }
  EXPECT_GE(stepping, 20);
  EXPECT_GT(nonzero, 0) << "the push should reach the rim and the device feel it";
  EXPECT_NE(replies.back().flags & DeviceBridge::kFlagNotStepping, 0u);  // answered while idling
  const BridgeCounters c = bridge.counters();
  EXPECT_EQ(c.replies, c.accepted);
  EXPECT_EQ(c.answer_samples, c.replies);
  loop.AttachBridge(nullptr);
}

#ifdef __linux__
TEST_F(HapticLoopBridgeTest, ARefusedPriorityIsReportedInTheStatsAndTheLoopStillRuns) {
  HapticLoopParams lp;
  lp.realtime = true;
  lp.realtime_priority = 12;
  HapticLoop loop(task_, lp);
  TaskState s;
  std::vector<double> obs(task_.obs_dim());
  task_.Reset(s, StartState(), obs.data());
  std::thread stepper([&] {
    const testing::ForbidRealtime forbid;
    const double push[3] = {0.5, 0.0, 0.0};
    for (int i = 0; i < 3; ++i) {
      StepResult r;
      loop.Step(s, push, obs.data(), &r, nullptr);
    }
  });
  stepper.join();
  const TickStats& st = loop.stats();
  EXPECT_EQ(st.ticks, 3 * task_.params().decision_period_ticks);
  EXPECT_FALSE(st.realtime_priority_applied);
  EXPECT_NE(st.realtime_priority_refusal.find("SCHED_FIFO priority 12 refused"), std::string::npos)
      << st.realtime_priority_refusal;
  loop.ResetStats();
  EXPECT_FALSE(loop.stats().realtime_priority_applied);
  EXPECT_TRUE(loop.stats().realtime_priority_refusal.empty());
  HapticLoopParams bad = lp;
  bad.realtime_priority = -1;
  testing::ExpectInvalid([&] { bad.Validate(); }, "realtime_priority");
}
#endif

TEST_F(HapticLoopBridgeTest, IdleRejectsNegativeSeconds) {
  HapticLoop loop(task_);
  testing::ExpectInvalid([&] { loop.Idle(-1.0); }, "seconds");
}

}  // namespace
}  // namespace hapticsim
