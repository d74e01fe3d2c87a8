#include "hapticsim/dci/device_bridge.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <stdexcept>
#include <thread>

#include "hapticsim/common/checks.hpp"

namespace hapticsim {
namespace {

using Clock = DeviceBridge::Clock;

constexpr unsigned char kMagic[4] = {'H', 'S', 'B', 'R'};
constexpr std::uint16_t kVersion = 1;
constexpr std::uint16_t kKindState = 1;
constexpr std::uint16_t kKindForce = 2;

// Little-endian field access, independent of the host's byte order.
std::uint64_t GetLE(const unsigned char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

void PutLE(unsigned char* p, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) p[i] = static_cast<unsigned char>((v >> (8 * i)) & 0xFF);
}

double GetF64(const unsigned char* p) {
  const std::uint64_t bits = GetLE(p, 8);
  double d;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

void PutF64(unsigned char* p, double d) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  PutLE(p, bits, 8);
}

std::int64_t Nanoseconds(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::int64_t RealtimeNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// Waits until `fd` is readable or `deadline` passes; true when readable.
bool WaitReadable(int fd, Clock::time_point deadline) {
  const auto remaining = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
  if (remaining.count() <= 0) return false;
  pollfd p{fd, POLLIN, 0};
#ifdef __linux__
  timespec ts{static_cast<time_t>(remaining.count() / 1000000000), static_cast<long>(remaining.count() % 1000000000)};
  const int r = ppoll(&p, 1, &ts, nullptr);
#else
  const int r = poll(&p, 1, static_cast<int>((remaining.count() + 999999) / 1000000));
#endif
  return r > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace

void DeviceBridgeParams::Validate() const {
  in_addr addr{};
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
    throw std::invalid_argument("host: expected an IPv4 address such as 127.0.0.1, got '" + host + "'");
  }
  if (port < 0 || port > 65535) {
    throw std::invalid_argument("port: must be in [0, 65535], got " + std::to_string(port));
  }
  RequirePositive("max_age_s", max_age_s);
  RequirePositive("watchdog_s", watchdog_s);
  RequirePositive("max_position_m", max_position_m);
  RequirePositive("max_speed_m_per_s", max_speed_m_per_s);
  RequireRealtimePriority("realtime_priority", realtime_priority);
}

DeviceBridge::DeviceBridge(const DeviceBridgeParams& params) : params_(params) {
  params_.Validate();
  input_.age_s = std::numeric_limits<double>::infinity();
  const std::string where = "device bridge udp://" + params_.host + ":" + std::to_string(params_.port);
  fd_ = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd_ < 0) throw std::runtime_error(where + ": socket: " + std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(params_.port));
  inet_pton(AF_INET, params_.host.c_str(), &addr.sin_addr);
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL, 0) | O_NONBLOCK) != 0) {
    const std::string error = std::strerror(errno);
    close(fd_);
    fd_ = -1;
    throw std::runtime_error(where + ": " + error);
  }
#ifdef SO_TIMESTAMPNS
  const int on = 1;
  setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);  // best effort: else the read time is used
#endif
  socklen_t len = sizeof addr;
  getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  if (pipe(wake_fds_) != 0) {
    const std::string error = std::strerror(errno);
    close(fd_);
    fd_ = -1;
    throw std::runtime_error(where + ": wake-up pipe: " + error);
  }
  for (const int fd : wake_fds_) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL, 0) | O_NONBLOCK);
}

DeviceBridge::~DeviceBridge() { Close(); }

void DeviceBridge::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_receiver_ = true;
    if (wake_fds_[1] >= 0) {
      const unsigned char byte = 1;
      [[maybe_unused]] const ssize_t n = write(wake_fds_[1], &byte, 1);  // the pipe is empty: cannot fail
    }
  }
  if (receiver_.joinable() && receiver_.get_id() != std::this_thread::get_id()) receiver_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  for (int* fd : {&fd_, &wake_fds_[0], &wake_fds_[1]}) {
    if (*fd >= 0) close(*fd);
    *fd = -1;
  }
}

void DeviceBridge::StartReceiver() {
  std::promise<void> scheduled;
  std::future<void> ready = scheduled.get_future();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (receiver_started_ || stop_receiver_) return;
    receiver_started_ = true;
    receiver_ = std::thread([this, scheduled = std::move(scheduled)]() mutable {
      const RealtimeScheduling s = SetCurrentThreadRealtime(params_.realtime_priority);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        receiver_scheduling_ = s;
      }
      scheduled.set_value();
      ReceiveLoop();
    });
  }
  ready.wait();
}

bool DeviceBridge::receiver_running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return receiver_started_ && !stop_receiver_;
}

RealtimeScheduling DeviceBridge::receiver_scheduling() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return receiver_scheduling_;
}

void DeviceBridge::ReceiveLoop() {
  while (true) {
    int fd;
    int wake;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_receiver_ || fd_ < 0) return;
      fd = fd_;
      wake = wake_fds_[0];
      CheckWatchdog(Clock::now());
    }
    {
      std::lock_guard<std::mutex> service(service_mutex_);
      Drain(fd);
    }
    // Sleeps until a datagram arrives or Close wakes it (EINTR just loops).
    pollfd p[2] = {{fd, POLLIN, 0}, {wake, POLLIN, 0}};
    poll(p, 2, -1);
  }
}

void DeviceBridge::SetReply(const Eigen::Vector3d& force_n, std::uint32_t flags) {
  std::lock_guard<std::mutex> lock(mutex_);
  reply_force_n_ = force_n.allFinite() ? force_n : Eigen::Vector3d::Zero();
  reply_flags_ = flags;
}

void DeviceBridge::CheckWatchdog(Clock::time_point now) const {
  if (tripped_ || !have_input_) return;
  const double silence = Seconds(now - last_valid_);
  if (silence > params_.watchdog_s) {
    tripped_ = true;
    last_trip_silence_s_ = silence;
    ++counters_.watchdog_trips;
  }
}

DeviceInput DeviceBridge::Input() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const Clock::time_point now = Clock::now();
  CheckWatchdog(now);
  DeviceInput in = input_;
  in.accepted = counters_.accepted;
  in.age_s = have_input_ ? Seconds(now - last_valid_) : std::numeric_limits<double>::infinity();
  in.watchdog_tripped = tripped_;
  in.last_trip_silence_s = last_trip_silence_s_;
  return in;
}

BridgeCounters DeviceBridge::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  BridgeCounters c = counters_;
  c.answer_samples = answer_us_.count();
  c.median_answer_us = answer_us_.Percentile(0.5);
  c.p99_answer_us = answer_us_.Percentile(0.99);
  c.max_answer_us = answer_us_.max();
  return c;
}

void DeviceBridge::ResetAnswerTimes() {
  std::lock_guard<std::mutex> lock(mutex_);
  answer_us_.Clear();
}

void DeviceBridge::ServiceUntil(Clock::time_point deadline) {
  if (receiver_running()) {  // the receive thread answers
    std::this_thread::sleep_until(deadline);
    return;
  }
  std::lock_guard<std::mutex> service(service_mutex_);
  ServiceLocked(deadline);
}

void DeviceBridge::ServiceLocked(Clock::time_point deadline) {
  while (true) {
    int fd;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fd = fd_;
      CheckWatchdog(Clock::now());
    }
    if (fd < 0) {
      std::this_thread::sleep_until(deadline);
      return;
    }
    Drain(fd);
    if (!WaitReadable(fd, deadline)) {
      if (Clock::now() >= deadline) return;
    }
  }
}

void DeviceBridge::Drain(int fd) {
  unsigned char buffer[2048];
  while (true) {
    sockaddr_in from{};
    iovec iov{buffer, sizeof buffer};
    alignas(cmsghdr) unsigned char control[128];
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(fd, &msg, 0);
    if (n < 0) return;  // EAGAIN (nothing left) or an error: nothing to answer
    std::int64_t arrived_ns = -1;
#ifdef SCM_TIMESTAMPNS
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        arrived_ns = static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
      }
    }
#endif
    if (arrived_ns < 0) arrived_ns = RealtimeNs();
    Handle(buffer, static_cast<long>(n), &from, static_cast<unsigned>(msg.msg_namelen), Clock::now(), arrived_ns);
  }
}

void DeviceBridge::Handle(const unsigned char* d, long size, const void* from, unsigned from_len, Clock::time_point now,
                          std::int64_t arrived_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  BridgeCounters& c = counters_;
  ++c.received;
  if (size != kStateBytes || std::memcmp(d, kMagic, 4) != 0 || GetLE(d + 4, 2) != kVersion ||
      GetLE(d + 6, 2) != kKindState) {
    ++c.malformed;
    return;
  }
  const auto seq = static_cast<std::uint32_t>(GetLE(d + 8, 4));
  const std::uint64_t send_ns = GetLE(d + 12, 8);
  Eigen::Vector3d p, v;
  for (int i = 0; i < 3; ++i) {
    p[i] = GetF64(d + 20 + 8 * i);
    v[i] = GetF64(d + 44 + 8 * i);
  }
  const auto buttons = static_cast<std::uint32_t>(GetLE(d + 68, 4));
  if (!p.allFinite() || !v.allFinite()) {
    ++c.malformed;
    return;
  }
  if (p.norm() > params_.max_position_m || v.norm() > params_.max_speed_m_per_s) {
    ++c.out_of_range;
    return;
  }
  const auto* sender = static_cast<const sockaddr_in*>(from);
  const bool same_device = have_device_ && sender->sin_addr.s_addr == device_ip_ && sender->sin_port == device_port_;
  if (have_device_ && !same_device) {
    if (!tripped_) {  // another sender while the device is live: ignored
      ++c.stale;
      return;
    }
    have_seq_ = false;  // a new device session (e.g. the driver restarted)
    have_min_delay_ = false;
  }
  if (have_seq_) {
    const std::uint32_t ahead = seq - last_seq_;  // modulo 2^32
    if (ahead == 0 || ahead >= 0x80000000u) {     // a duplicate or an older datagram
      ++c.stale;
      return;
    }
  }
  // The one-way delay on two unsynchronised clocks: only its excess over the smallest one matters.
  const auto delay_ns = static_cast<std::int64_t>(static_cast<std::uint64_t>(Nanoseconds(now)) - send_ns);
  if (!have_min_delay_ || delay_ns < min_delay_ns_) {
    min_delay_ns_ = delay_ns;
    have_min_delay_ = true;
  }
  if (static_cast<double>(delay_ns - min_delay_ns_) * 1e-9 > params_.max_age_s) {
    ++c.stale;
    return;
  }
  ++c.accepted;
  have_device_ = true;
  device_ip_ = sender->sin_addr.s_addr;
  device_port_ = sender->sin_port;
  have_seq_ = true;
  last_seq_ = seq;
  input_.seq = seq;
  input_.position_m = p;
  input_.velocity_m_per_s = v;
  input_.buttons = buttons;
  have_input_ = true;
  last_valid_ = now;
  const std::uint32_t flags = reply_flags_ | (tripped_ ? kFlagWatchdog : 0u);
  tripped_ = false;

  unsigned char out[kForceBytes];
  std::memcpy(out, kMagic, 4);
  PutLE(out + 4, kVersion, 2);
  PutLE(out + 6, kKindForce, 2);
  PutLE(out + 8, ++reply_seq_, 4);
  PutLE(out + 12, seq, 4);
  PutLE(out + 16, send_ns, 8);
  for (int i = 0; i < 3; ++i) PutF64(out + 24 + 8 * i, reply_force_n_[i]);
  PutLE(out + 48, flags, 4);
  if (sendto(fd_, out, sizeof out, 0, static_cast<const sockaddr*>(from), static_cast<socklen_t>(from_len)) ==
      static_cast<ssize_t>(sizeof out)) {
    ++c.replies;
    answer_us_.Add(static_cast<double>(RealtimeNs() - arrived_ns) * 1e-3);
  }
}

}  // namespace hapticsim
