#include "brachio/runtime/realtime.h"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <utility>

namespace brachio::runtime {

double MonotonicNow() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

RealtimeSetup::RealtimeSetup(RealtimeSetup&& other) noexcept
    : fifo(other.fifo),
      memory_locked(other.memory_locked),
      cpu(other.cpu),
      cpus_awake(other.cpus_awake),
      note(std::move(other.note)),
      latency_fd_(std::exchange(other.latency_fd_, -1)) {}

RealtimeSetup& RealtimeSetup::operator=(RealtimeSetup&& other) noexcept {
  if (this != &other) {
    if (latency_fd_ >= 0) ::close(latency_fd_);
    fifo = other.fifo;
    memory_locked = other.memory_locked;
    cpu = other.cpu;
    cpus_awake = other.cpus_awake;
    note = std::move(other.note);
    latency_fd_ = std::exchange(other.latency_fd_, -1);
  }
  return *this;
}

RealtimeSetup::~RealtimeSetup() {
  if (latency_fd_ >= 0) ::close(latency_fd_);  // closing the file withdraws the request
}

RealtimeSetup PrepareRealtime(const RealtimeOptions& o) noexcept {
  RealtimeSetup s;
  if (o.keep_cpus_awake) {
    // The PM QoS interface: a 32-bit latency bound in µs, in force while the file is open.
    const int fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    const std::int32_t zero = 0;
    if (fd >= 0 && ::write(fd, &zero, sizeof zero) == static_cast<ssize_t>(sizeof zero)) {
      s.latency_fd_ = fd;
      s.cpus_awake = true;
    } else if (fd >= 0) {
      ::close(fd);
    }
  }
  if (o.fifo) {
    sched_param param{};
    param.sched_priority = 80;
    s.fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0;
    s.memory_locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  }
  if (o.cpu >= 0 && o.cpu < CPU_SETSIZE) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0) s.cpu = o.cpu;
  }
  s.note = fmt::format("SCHED_FIFO {}, memory {}, {}, CPU idle states {}, spin {:.0f} us before each deadline",
                       !o.fifo ? "not asked" : s.fifo ? "granted" : "not permitted",
                       s.memory_locked ? "locked" : "not locked", s.cpu >= 0 ? fmt::format("pinned to CPU {}", s.cpu) : "not pinned",
                       !o.keep_cpus_awake ? "allowed" : s.cpus_awake ? "held off" : "allowed (holding them off was not permitted)",
                       1e6 * o.spin);
  if (o.cpu >= 0 && s.cpu < 0) s.note += fmt::format(" (pinning to CPU {} refused)", o.cpu);
  return s;
}

double SleepUntil(double deadline, double spin) noexcept {
  const double wake = deadline - std::max(spin, 0.0);
  if (MonotonicNow() < wake) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(wake);
    ts.tv_nsec = static_cast<long>((wake - static_cast<double>(ts.tv_sec)) * 1e9);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      // a signal: sleep on to the same absolute time
    }
  }
  double now = MonotonicNow();
  while (now < deadline) now = MonotonicNow();
  return now - deadline;
}

JitterSummary SummarizeJitter(std::vector<double> v) {
  JitterSummary s;
  if (v.empty()) return s;
  const auto at = [&](double q) {
    const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
  };
  s.p50_us = at(0.5);
  s.p99_us = at(0.99);
  s.max_us = *std::max_element(v.begin(), v.end());
  return s;
}

}  // namespace brachio::runtime
