#pragma once
/// @file Keeping deadlines on a general-purpose Linux: the control loop's clock and scheduling.
///
/// A tick waits for its absolute deadline on CLOCK_MONOTONIC with clock_nanosleep until `spin`
/// seconds before it, then busy-waits the last stretch: waking a sleeping CPU takes tens to
/// hundreds of microseconds on a virtual machine (its idle states), a spin of a few hundred
/// microseconds takes that out of the jitter. An idle CPU is also the cause of the worst
/// outliers: a virtual CPU that halts is given back by the host up to milliseconds late. So the
/// setup also keeps the CPUs out of their idle states while it lives (a PM QoS request of 0 µs
/// on /dev/cpu_dma_latency, held open; the kernel then polls instead of halting), as real-time
/// Linux tools do. SCHED_FIFO and locked memory are asked for and used when granted (said when
/// not); the thread can be pinned to one CPU.

#include <string>
#include <vector>

namespace brachio::runtime {

struct RealtimeOptions {
  double spin = 3e-4;   ///< s before each deadline spent busy-waiting (0: sleep all the way)
  int cpu = -1;         ///< pin the thread to this CPU (-1: no pinning)
  bool fifo = true;     ///< ask for SCHED_FIFO priority 80 and lock memory
  bool keep_cpus_awake = true;  ///< hold the CPUs out of idle states (/dev/cpu_dma_latency 0)
};

/// What the operating system granted. Holds the idle-state request: keep it alive for as long
/// as the loop runs (it is released when the setup is destroyed). Move-only.
class RealtimeSetup {
 public:
  RealtimeSetup() = default;
  RealtimeSetup(RealtimeSetup&& other) noexcept;
  RealtimeSetup& operator=(RealtimeSetup&& other) noexcept;
  RealtimeSetup(const RealtimeSetup&) = delete;
  RealtimeSetup& operator=(const RealtimeSetup&) = delete;
  ~RealtimeSetup();

  bool fifo = false;           ///< SCHED_FIFO granted
  bool memory_locked = false;  ///< mlockall granted
  int cpu = -1;                ///< the CPU the thread is pinned to (-1: none)
  bool cpus_awake = false;     ///< the idle-state request is held
  std::string note;            ///< one line saying all of it

 private:
  friend RealtimeSetup PrepareRealtime(const RealtimeOptions& options) noexcept;
  int latency_fd_ = -1;  // /dev/cpu_dma_latency, open while the request holds
};

/// Applies the options to the calling thread (and, for idle states, the machine). Never throws:
/// a refused request is reported.
RealtimeSetup PrepareRealtime(const RealtimeOptions& options) noexcept;

/// CLOCK_MONOTONIC, s.
double MonotonicNow() noexcept;

/// Waits until `deadline` (MonotonicNow seconds): sleeps until `spin` before it, then spins.
/// Returns how late it woke, s (≥ 0).
double SleepUntil(double deadline, double spin) noexcept;

/// Wake-up lateness of a run's ticks: percentiles and maximum, µs.
struct JitterSummary {
  double p50_us = 0.0, p99_us = 0.0, max_us = 0.0;
};
JitterSummary SummarizeJitter(std::vector<double> lateness_us);

}  // namespace brachio::runtime
