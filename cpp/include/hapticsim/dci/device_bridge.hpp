// The simulation side of the UDP bridge for physical haptic devices (issue 12, section 3): a device
// driver's 1 kHz loop sends its handle's state, the simulation answers each state datagram with the
// force rendered on the haptic loop's current tick.
//
// Datagram layout, version 1 (little-endian, no padding; the reference device side and the full
// field list are in python/hapticsim/dci/bridge.py):
//   STATE device -> simulation, 72 bytes: magic "HSBR", u16 version 1, u16 kind 1, u32 seq,
//         u64 send_time_ns, f64 position_m[3], f64 velocity_m_per_s[3], u32 buttons.
//   FORCE simulation -> device, 52 bytes: magic, u16 version 1, u16 kind 2, u32 reply seq,
//         u32 echo_seq, u64 echo_time_ns, f64 force_n[3], u32 flags (kFlag* below).
//
// Who answers. Normally the bridge's own receive thread (StartReceiver): it blocks on the socket and
// answers each datagram the moment it arrives with the reply set last (SetReply), which the haptic
// loop sets to each tick's rendered force as soon as the tick is computed. A reply's force is thus the
// newest computed tick's, at most one tick (1 ms) old while the loop steps; between two decision steps
// (the loop's thread back in its caller, e.g. Python) the last tick's force is held. The thread runs
// at SCHED_FIFO params.realtime_priority when that is > 0 and the OS allows it (receiver_scheduling()
// says whether it did; a refusal leaves it at normal priority). Without a receive thread, ServiceUntil
// answers from the calling thread: the HapticLoop's thread then waits for each tick's slot inside it
// (and in Idle), and answers what is waiting after each tick in simulated time. While the receive
// thread runs, ServiceUntil only waits (one thread owns the socket). ServiceUntil calls are
// serialised; the accessors (Input, counters, SetReply) may be called from any thread.
//
// Safety (per datagram, nothing a datagram holds can throw):
//   - wrong size, magic, version or kind, or a non-finite number: counted as malformed, dropped;
//   - |position| > max_position_m or |velocity| > max_speed_m_per_s: counted as out_of_range, dropped;
//   - seq not newer than the last accepted one (duplicate, reordered; seq wraps at 2^32) or older than
//     max_age_s: counted as stale, ignored. The age is the datagram's one-way delay (receive time
//     minus send_time_ns, each on its own clock) in excess of the smallest delay seen so far, so no
//     clock synchronisation is needed.
//   - one device at a time: the sender of the first accepted datagram is the device; a datagram from
//     another address is stale while the device is live, and starts a new device session (seq and
//     delay history forgotten: a restarted driver counts from 1 again) once the watchdog has tripped.
//   - watchdog: no accepted datagram for watchdog_s trips it (counted once per silence); whoever
//     drives the handle from Input() must then render zero operator force. It is re-evaluated by
//     every ServiceUntil, every wake-up of the receive thread and every Input() call, so it is exact
//     whenever it is read.
#pragma once

#include <Eigen/Core>

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "hapticsim/dci/realtime_thread.hpp"
#include "hapticsim/dci/timing_histogram.hpp"

namespace hapticsim {

struct DeviceBridgeParams {
  std::string host = "127.0.0.1";   // IPv4 address to bind (0.0.0.0 only when asked: anyone can drive)
  int port = 47810;                 // UDP port, 0 = any free port
  double max_age_s = 0.005;         // older datagrams are ignored, > 0
  double watchdog_s = 0.010;        // silence that releases the input, > 0
  double max_position_m = 10.0;     // |position| bound, > 0
  double max_speed_m_per_s = 10.0;  // |velocity| bound, > 0
  int realtime_priority = 0;        // the receive thread's SCHED_FIFO priority, 1..99; 0 = normal scheduling

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

struct BridgeCounters {
  std::int64_t received = 0;  // datagrams read
  std::int64_t accepted = 0;
  std::int64_t malformed = 0;
  std::int64_t out_of_range = 0;
  std::int64_t stale = 0;
  std::int64_t replies = 0;  // FORCE datagrams sent
  std::int64_t watchdog_trips = 0;
  // The simulation side's share of the round trip: from a datagram's arrival at the socket (the
  // kernel's receive time stamp, SO_TIMESTAMPNS; on other systems the time it was read) to its reply
  // being sent, over the answered datagrams; percentiles with 1 us resolution (TimingHistogram).
  std::int64_t answer_samples = 0;
  double median_answer_us = 0.0;
  double p99_answer_us = 0.0;
  double max_answer_us = 0.0;
};

// The newest accepted device state, as the simulation should use it now.
struct DeviceInput {
  std::int64_t accepted = 0;  // BridgeCounters::accepted when taken (changes when a new state arrives)
  std::uint32_t seq = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();
  std::uint32_t buttons = 0;
  double age_s = 0.0;                // since it was received (s); infinite before the first
  bool watchdog_tripped = true;      // no accepted datagram for watchdog_s (true before the first)
  double last_trip_silence_s = 0.0;  // silence when the watchdog last tripped (s; 0 before any trip)
};

class DeviceBridge {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::uint32_t kFlagWatchdog = 1;     // the watchdog had tripped before this datagram
  static constexpr std::uint32_t kFlagNotStepping = 2;  // no episode is being stepped (zero force)
  static constexpr int kStateBytes = 72;
  static constexpr int kForceBytes = 52;

  // Binds the UDP socket; throws std::invalid_argument for bad params, std::runtime_error naming
  // host:port when the socket cannot be opened or bound.
  explicit DeviceBridge(const DeviceBridgeParams& params);
  ~DeviceBridge();
  DeviceBridge(const DeviceBridge&) = delete;
  DeviceBridge& operator=(const DeviceBridge&) = delete;

  const DeviceBridgeParams& params() const { return params_; }
  int port() const { return port_; }  // the bound port (the chosen one when params.port is 0)

  // Answers every datagram waiting now or arriving before `deadline`, then returns (at once when the
  // deadline has passed, after one non-blocking read). A closed bridge, or one whose receive thread
  // runs, just waits.
  void ServiceUntil(Clock::time_point deadline);
  // What the following replies carry: the force to render (N, world) and the flags.
  void SetReply(const Eigen::Vector3d& force_n, std::uint32_t flags);

  // Starts the receive thread (idempotent; not after Close): from then on it answers every datagram.
  // Returns once the thread has set its scheduling (receiver_scheduling() is then final).
  void StartReceiver();
  bool receiver_running() const;
  // The receive thread's scheduling (requested priority 0 and not applied before StartReceiver).
  RealtimeScheduling receiver_scheduling() const;

  DeviceInput Input() const;
  BridgeCounters counters() const;
  // Clears the arrival-to-reply times (BridgeCounters::answer_*), e.g. at a benchmark phase's start.
  void ResetAnswerTimes();
  // Stops the receive thread and closes the socket (idempotent); later ServiceUntil calls only wait.
  void Close();

 private:
  // `arrived_ns`: the datagram's arrival (CLOCK_REALTIME ns of the kernel's stamp, or -1 when none).
  void Handle(const unsigned char* data, long size, const void* from, unsigned from_len, Clock::time_point now,
              std::int64_t arrived_ns);
  void CheckWatchdog(Clock::time_point now) const;
  void ServiceLocked(Clock::time_point deadline);  // with service_mutex_ held
  void Drain(int fd);                              // answers what is waiting, with service_mutex_ held
  void ReceiveLoop();

  DeviceBridgeParams params_;
  std::mutex service_mutex_;  // one reader of the socket at a time (a ServiceUntil or the receive thread)
  std::thread receiver_;
  int wake_fds_[2] = {-1, -1};  // a pipe: Close writes to it to wake the receive thread
  int fd_ = -1;
  int port_ = 0;
  mutable std::mutex mutex_;  // guards everything below
  mutable BridgeCounters counters_;
  bool have_device_ = false;
  std::uint32_t device_ip_ = 0;  // the device's address (network byte order) and port
  std::uint16_t device_port_ = 0;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
  bool have_min_delay_ = false;
  std::int64_t min_delay_ns_ = 0;
  DeviceInput input_;
  bool have_input_ = false;
  Clock::time_point last_valid_;
  mutable bool tripped_ = true;
  mutable double last_trip_silence_s_ = 0.0;
  Eigen::Vector3d reply_force_n_ = Eigen::Vector3d::Zero();
  std::uint32_t reply_flags_ = kFlagNotStepping;
  std::uint32_t reply_seq_ = 0;
  TimingHistogram answer_us_;
  bool receiver_started_ = false;
  bool stop_receiver_ = false;
  RealtimeScheduling receiver_scheduling_;
};

}  // namespace hapticsim
