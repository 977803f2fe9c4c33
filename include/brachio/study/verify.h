#pragma once
/// @file Verification through the runtime stack: a controller config run on N sampled robots
/// (study/uncertainty.h), each the whole task through the Supervisor and the SimulatedRobot at
/// the control rate, lock-step: what would run on the robot, not the continuous law. The
/// success probability with its 95 % Wilson interval, the failures by reason, the worst miss,
/// the peak voltage and elbow speed. Sample i is drawn from its own seed when a thread takes
/// it, the same whatever the number of threads and ranks; the outcomes come back in index order
/// as they finish (VerifyOptions::on_sample) and are not kept: memory stays bounded whatever
/// the number of samples.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "brachio/config/controller_config.h"
#include "brachio/model/parameters.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/study/distributed.h"
#include "brachio/study/uncertainty.h"

namespace brachio::study {

struct SampleOutcome;

struct VerifyOptions {
  int samples = 100;
  std::uint64_t first_sample = 0;  ///< sample indices first_sample .. first_sample + samples − 1
  runtime::TaskStart start = runtime::TaskStart::kCeiling;
  int rungs = 3;
  int threads = 1;
  double max_time = 60.0;  ///< s of task time per sample (a safe stop past it)
  /// An append-only results file ("" for none): each finished sample is appended as it
  /// finishes, under a header naming what is verified (a hash of the config, the uncertainty
  /// file, the robot's model and the sample range). Started again with the same inputs, the
  /// verification skips what the file holds (a last line cut short by a kill is dropped), so a
  /// killed run resumed ends with results identical to an uninterrupted one. A file of a
  /// different verification is refused (InputError naming it).
  std::string results_path;
  /// Each sample's outcome, in index order, on the calling thread (rank 0) as it comes (those
  /// from the results file first): what a caller writes per sample. May be empty.
  std::function<void(const SampleOutcome&)> on_sample;
  /// A stop flag and the estimate of the time left (study/distributed.h).
  WorkHooks hooks;
};

/// What one sample did.
struct SampleOutcome {
  std::uint64_t index = 0;
  std::uint64_t seed = 0;
  std::vector<double> values;  ///< the drawn values (Sample::values: the quantities in the file's order, SI)
  runtime::Outcome outcome = runtime::Outcome::kRunning;
  std::string reason;
  int rungs_completed = 0;
  /// Smallest true distance of the free gripper to the bar it was swinging for, over the swing
  /// the task ended in, m (NaN when the task completed).
  double miss = 0.0;
  double peak_voltage = 0.0;      ///< V, commanded
  double peak_elbow_speed = 0.0;  ///< rad/s, true
  double duration = 0.0;          ///< s of task time
  long packets_lost = 0;
  bool success() const noexcept { return outcome == runtime::Outcome::kCompleted; }
};

struct Percentiles {
  double p50 = 0.0, p95 = 0.0, max = 0.0;
};

/// What Verify reports, from streaming estimates over the samples as they come in index order
/// (no sample is kept): counts, the worst miss and the maxima exactly; the p50 and p95 from the
/// values of at most kPercentileSamples samples, those whose scrambled index is smallest (a
/// uniform subsample chosen by index alone; exact up to that many samples).
struct VerifyResult {
  long samples = 0;                   ///< the samples taken (all of them unless stopped)
  long successes = 0;
  double success_probability = 0.0;
  Interval interval;                  ///< 95 % Wilson
  std::map<std::string, long> failures;  ///< reason → count
  double worst_miss = 0.0;            ///< m, over the failed samples (NaN if none failed)
  Percentiles peak_voltage, peak_elbow_speed;
  long percentile_samples = 0;        ///< the samples the p50 and p95 are from
  double wall_seconds = 0.0;
  /// How the work ended: `here` false on the MPI ranks other than 0 (which computed samples but
  /// hold no results), `resumed` samples taken from the results file, `stopped_by` a stop signal
  /// (the figures then cover only the samples before the first one missing).
  WorkEnd work;
};

/// The most samples the percentiles of a VerifyResult are taken from.
inline constexpr std::size_t kPercentileSamples = 65536;

/// A quantity's p50, p95 and max over samples in bounded memory: the max exactly, the p50 and
/// p95 from the values of at most kPercentileSamples samples, those whose scrambled index
/// (splitmix64's finaliser, a bijection) is smallest: a uniform subsample chosen by index
/// alone, the same whatever order the samples come in; every sample up to that many.
class PercentileSketch {
 public:
  void Add(std::uint64_t index, double value);
  Percentiles Get() const;
  /// The samples the percentiles are from.
  long kept() const noexcept { return static_cast<long>(kept_.size()); }

 private:
  static bool ByKey(const std::pair<std::uint64_t, double>& a, const std::pair<std::uint64_t, double>& b) noexcept;
  std::vector<std::pair<std::uint64_t, double>> kept_;  // a max-heap by scrambled index
  double max_ = -std::numeric_limits<double>::infinity();
};

/// Runs `options.samples` samples of `u` around `plant` (the robot's nominal model, both its
/// pivots when it has a pivot_b: Sample::plant_b; the
/// controller runs `config` unchanged), on `options.threads` threads, and across MPI ranks when
/// launched by mpirun (study/distributed.h; the result is on rank 0). `progress(done, total)` is called from the calling
/// thread as samples finish (may be empty). Throws InputError for a config the task cannot run
/// or a distribution that cannot be drawn.
VerifyResult Verify(const config::ControllerConfig& config, const model::RobotModel& plant, const Uncertainty& u,
                    const VerifyOptions& options, const std::function<void(long, long)>& progress = {});
/// The same for a robot with one set of parameters for both pivots.
inline VerifyResult Verify(const config::ControllerConfig& config, const model::Parameters& plant, const Uncertainty& u,
                           const VerifyOptions& options, const std::function<void(long, long)>& progress = {}) {
  model::RobotModel robot;
  robot.parameters = plant;
  return Verify(config, robot, u, options, progress);
}

/// Runs one sample (what Verify runs for each index).
SampleOutcome RunSample(const config::ControllerConfig& config, const runtime::SupervisorOptions& task,
                        const Sample& sample);

}  // namespace brachio::study
