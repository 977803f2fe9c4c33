#include "brachio/study/verify.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <memory>
#include <sstream>
#include <fstream>
#include <iterator>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>

#include <fmt/format.h>

#include "brachio/common/error.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/study/distributed.h"
#include "brachio/study/results_file.h"
#include "brachio/io/hash.h"

namespace brachio::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The simulated robot as the verification sees it: readings lost with a probability (seeded,
// counted), and the truth the task's figures need (the free gripper's distance to the bar it
// swings for, the true elbow speed), tracked each tick.
class ObservedRobot final : public runtime::RobotInterface {
 public:
  ObservedRobot(runtime::SimulatedRobot& robot, std::vector<double> bars, double loss, std::uint64_t seed)
      : robot_(robot), bars_(std::move(bars)), loss_(loss), rng_(seed ^ 0x6c6f737370616b74ULL) {}

  bool Exchange(const runtime::Command& command, runtime::SensorReading& reading) noexcept override {
    runtime::SensorReading next;
    const bool fresh = robot_.Exchange(command, next);
    Observe();
    if (loss_ > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < loss_) {
      ++lost_;
      return false;  // the reading never arrived: the caller keeps its last one
    }
    reading = next;
    return fresh;
  }
  bool Truth(runtime::RobotTruth& truth) const noexcept override { return robot_.Truth(truth); }
  long ReadingsLost() const noexcept override { return lost_; }

  double miss() const noexcept { return swing_min_; }
  double peak_elbow_speed() const noexcept { return peak_elbow_speed_; }

 private:
  void Observe() noexcept {
    const int pivot_bar = robot_.pivot_bar();
    if (pivot_bar != swing_bar_) {  // a new swing (or the first)
      swing_bar_ = pivot_bar;
      swing_min_ = kNaN;
    }
    const int free_arm = 1 - robot_.pivot_arm();
    const bool swinging = !robot_.fallen() && robot_.held_bar(robot_.pivot_arm()) >= 0 && robot_.held_bar(free_arm) < 0;
    if (!swinging) return;
    peak_elbow_speed_ = std::max(peak_elbow_speed_, std::abs(robot_.state()[3]));
    const auto target = static_cast<std::size_t>(pivot_bar + 1);
    if (target >= bars_.size()) return;
    const double d = (robot_.FreeGripperPosition() - model::Vector2(bars_[target], 0.0)).norm();
    if (!(d >= swing_min_)) swing_min_ = d;  // also replaces NaN
  }

  runtime::SimulatedRobot& robot_;
  std::vector<double> bars_;
  double loss_;
  std::mt19937_64 rng_;
  long lost_ = 0;
  int swing_bar_ = -1;
  double swing_min_ = kNaN;
  double peak_elbow_speed_ = 0.0;
};

// A sample's outcome as one line of text, numbers with round-trip precision, and back.
std::string Serialize(const SampleOutcome& o) {
  std::string out = fmt::format("{} {} {} {} {:.17g} {:.17g} {:.17g} {:.17g} {} {}", o.index, o.seed, static_cast<int>(o.outcome),
                                o.rungs_completed, o.miss, o.peak_voltage, o.peak_elbow_speed, o.duration, o.packets_lost,
                                o.values.size());
  for (double v : o.values) out += fmt::format(" {:.17g}", v);
  return out + " " + o.reason;
}

SampleOutcome Deserialize(const std::string& text) {
  SampleOutcome o;
  std::istringstream in(text);
  int outcome = 0;
  std::size_t n = 0;
  std::string miss;
  in >> o.index >> o.seed >> outcome >> o.rungs_completed >> miss >> o.peak_voltage >> o.peak_elbow_speed >> o.duration >>
      o.packets_lost >> n;
  o.miss = std::strtod(miss.c_str(), nullptr);  // "nan" for a completed task
  o.outcome = static_cast<runtime::Outcome>(outcome);
  o.values.resize(n);
  for (double& v : o.values) in >> v;
  in.get();
  std::getline(in, o.reason);
  return o;
}

// What a results file's header hashes: the config as written, the uncertainty file's bytes,
// the robot's model, the task and the sample range.
std::string ResultsKey(const config::ControllerConfig& config, const model::Parameters& p, const Uncertainty& u,
                       const VerifyOptions& o) {
  return fmt::format(
      "{}\n{}\n{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n"
      "{} {} {} {} {:.17g}",
      config::ConfigToYaml(config), u.sha256, p.m1, p.m2, p.I1, p.I2, p.l1, p.l2, p.lc1, p.lc2, p.d1, p.d2, p.c1, p.c2, p.K,
      p.g, o.samples, o.first_sample, NameOf(o.start), o.rungs, o.max_time);
}

Percentiles PercentilesOf(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&v](double q) {
    const double position = q * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(position));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (position - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  p.p50 = at(0.5);
  p.p95 = at(0.95);
  p.max = v.back();
  return p;
}

}  // namespace

SampleOutcome RunSample(const config::ControllerConfig& config, const runtime::SupervisorOptions& task,
                        const Sample& sample) {
  runtime::SupervisorOptions t = task;
  if (sample.has_kick) t.kick = sample.kick;
  runtime::Supervisor supervisor;
  supervisor.Configure(config, t);
  const std::vector<double> bars = runtime::TaskBars(config, t.start, t.rungs);
  runtime::SimulatedRobot robot(sample.plant, bars, t.start, sample.robot);
  ObservedRobot observed(robot, bars, sample.packet_loss, sample.seed);
  runtime::RunOptions run;
  run.max_time = t.start == runtime::TaskStart::kHanging ? 60.0 : 30.0;
  run.seed = sample.seed;
  const runtime::RunResult r = runtime::RunTask(supervisor, config, observed, run);
  SampleOutcome out;
  out.index = sample.index;
  out.seed = sample.seed;
  out.values = sample.values;
  out.outcome = r.outcome;
  out.reason = r.reason;
  out.rungs_completed = r.rungs_completed;
  out.miss = r.outcome == runtime::Outcome::kCompleted ? kNaN : observed.miss();
  out.peak_voltage = r.peak_voltage;
  out.peak_elbow_speed = observed.peak_elbow_speed();
  out.duration = r.duration;
  out.packets_lost = r.packets_lost;
  return out;
}

VerifyResult Verify(const config::ControllerConfig& config, const model::Parameters& plant, const Uncertainty& u,
                    const VerifyOptions& options, const std::function<void(long, long)>& progress) {
  if (options.samples < 1 || options.samples > 10000000) {
    throw InputError("verify options", "samples", "expected 1 to 10,000,000 samples");
  }
  if (options.threads < 1 || options.threads > 256) throw InputError("verify options", "threads", "expected 1 to 256 threads");
  runtime::SupervisorOptions task;
  task.start = options.start;
  task.rungs = options.rungs;
  {
    runtime::Supervisor check;  // a config the task cannot run is refused before any sample runs
    check.Configure(config, task);
  }
  model::RobotModel nominal_model = config.model;
  nominal_model.parameters = plant;
  const runtime::SimulatedRobotOptions nominal_robot = runtime::SimulatedRobotOptionsFor(config, nominal_model, 1);
  const config::Kick* kick = config.swingup ? config::KickOf(*config.swingup) : nullptr;
  // Draw every sample first (cheap, and a distribution that cannot be drawn is an input error
  // before anything runs), then run them on the threads.
  std::vector<Sample> samples;
  samples.reserve(static_cast<std::size_t>(options.samples));
  for (int i = 0; i < options.samples; ++i) {
    samples.push_back(DrawSample(u, options.first_sample + static_cast<std::uint64_t>(i), plant, nominal_robot, kick));
  }
  VerifyResult result;
  result.rows.resize(samples.size());
  const auto wall_start = std::chrono::steady_clock::now();
  // On this process's threads, or across MPI ranks (study/distributed.h), resumed from the
  // results file: each sample's outcome travels as text and lands in index order.
  ResultsSpec file;
  if (!options.results_path.empty()) {
    file.path = options.results_path;
    file.header = ResultsHeader("verify", ResultsKey(config, plant, u, options));
    file.inputs = "the config, the uncertainty file, the robot's model, the task or the sample range";
  }
  const bool gathered = RunResumable(
      options.samples, options.threads, file,
      [&](long i) { return Serialize(RunSample(config, task, samples[static_cast<std::size_t>(i)])); },
      [&](long i, const std::string& bytes) { result.rows[static_cast<std::size_t>(i)] = Deserialize(bytes); },
      progress, &result.resumed);
  if (!gathered) {
    result.gathered = false;
    result.rows.clear();
    return result;
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  result.samples = options.samples;
  result.worst_miss = kNaN;
  std::vector<double> voltages, speeds;
  for (const SampleOutcome& row : result.rows) {
    voltages.push_back(row.peak_voltage);
    speeds.push_back(row.peak_elbow_speed);
    if (row.success()) {
      ++result.successes;
      continue;
    }
    ++result.failures[row.reason];
    if (std::isfinite(row.miss) && !(row.miss <= result.worst_miss)) result.worst_miss = row.miss;
  }
  result.success_probability = static_cast<double>(result.successes) / static_cast<double>(result.samples);
  result.interval = WilsonInterval(result.successes, result.samples);
  result.peak_voltage = PercentilesOf(voltages);
  result.peak_elbow_speed = PercentilesOf(speeds);
  return result;
}

}  // namespace brachio::study
