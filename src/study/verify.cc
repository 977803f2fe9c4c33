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
#include <map>
#include <utility>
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
  ObservedRobot(runtime::SimulatedRobot& robot, std::vector<world::Point> bars, double loss, std::uint64_t seed)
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
    const double d = (robot_.FreeGripperPosition() - model::AsVector(bars_[target])).norm();
    if (!(d >= swing_min_)) swing_min_ = d;  // also replaces NaN
  }

  runtime::SimulatedRobot& robot_;
  std::vector<world::Point> bars_;  // where the robot's bars really are
  double loss_;
  std::mt19937_64 rng_;
  long lost_ = 0;
  int swing_bar_ = -1;
  double swing_min_ = kNaN;
  double peak_elbow_speed_ = 0.0;
};

// A sample's outcome as one line of text, numbers with round-trip precision, and back. A task
// that completed has no miss: written "-" (files of earlier versions hold "nan"; both read back).
std::string Serialize(const SampleOutcome& o) {
  const std::string miss = std::isfinite(o.miss) ? fmt::format("{:.17g}", o.miss) : std::string("-");
  std::string out = fmt::format("{} {} {} {} {} {:.17g} {:.17g} {:.17g} {} {}", o.index, o.seed, static_cast<int>(o.outcome),
                                o.rungs_completed, miss, o.peak_voltage, o.peak_elbow_speed, o.duration, o.packets_lost,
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
  o.miss = miss == "-" ? kNaN : std::strtod(miss.c_str(), nullptr);  // none for a completed task
  o.outcome = static_cast<runtime::Outcome>(outcome);
  o.values.resize(n);
  for (double& v : o.values) in >> v;
  in.get();
  std::getline(in, o.reason);
  return o;
}

// What a results file's header hashes: the config as written, the uncertainty file's bytes,
// the robot's model, the task and the sample range.
std::string ResultsKey(const config::ControllerConfig& config, const model::RobotModel& plant, const Uncertainty& u,
                       const VerifyOptions& o) {
  // The pivot-B line only for a robot that has one: a results file of a one-pivot robot keeps its key.
  return fmt::format("{}\n{}\n{}\n{}{} {} {} {} {:.17g}", config::ConfigToYaml(config), u.sha256,
                     model::ParametersKey(plant.parameters),
                     plant.pivot_b ? "pivot_b " + model::ParametersKey(*plant.pivot_b) + "\n" : std::string(), o.samples,
                     o.first_sample, NameOf(o.start), o.rungs, o.max_time);
}

// The percentiles of `v` (sorted in place), interpolated between neighbours.
Percentiles PercentilesOf(std::vector<double>& v) {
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

// A sample index scrambled (splitmix64's finaliser, a bijection): which samples the percentiles
// keep.
std::uint64_t Scramble(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// The statistics Verify reports, taken sample by sample.
class Statistics {
 public:
  void Add(const SampleOutcome& row) {
    ++samples_;
    voltage_.Add(row.index, row.peak_voltage);
    speed_.Add(row.index, row.peak_elbow_speed);
    if (row.success()) {
      ++successes_;
      return;
    }
    ++failures_[row.reason];
    if (std::isfinite(row.miss) && !(row.miss <= worst_miss_)) worst_miss_ = row.miss;
  }
  void Into(VerifyResult& r) const {
    r.samples = samples_;
    r.successes = successes_;
    r.failures = failures_;
    r.worst_miss = worst_miss_;
    r.success_probability = samples_ > 0 ? static_cast<double>(successes_) / static_cast<double>(samples_) : 0.0;
    r.interval = WilsonInterval(successes_, samples_);
    r.peak_voltage = voltage_.Get();
    r.peak_elbow_speed = speed_.Get();
    r.percentile_samples = voltage_.kept();
  }

 private:
  long samples_ = 0, successes_ = 0;
  std::map<std::string, long> failures_;
  double worst_miss_ = kNaN;
  PercentileSketch voltage_, speed_;
};

}  // namespace

void PercentileSketch::Add(std::uint64_t index, double value) {
  max_ = std::max(max_, value);
  const std::pair<std::uint64_t, double> entry{Scramble(index), value};
  if (kept_.size() < kPercentileSamples) {
    kept_.push_back(entry);
    std::push_heap(kept_.begin(), kept_.end(), ByKey);
  } else if (entry.first < kept_.front().first) {
    std::pop_heap(kept_.begin(), kept_.end(), ByKey);
    kept_.back() = entry;
    std::push_heap(kept_.begin(), kept_.end(), ByKey);
  }
}

Percentiles PercentileSketch::Get() const {
  std::vector<double> values;
  values.reserve(kept_.size());
  for (const auto& [key, value] : kept_) values.push_back(value);
  Percentiles p = PercentilesOf(values);
  if (!kept_.empty()) p.max = max_;
  return p;
}

bool PercentileSketch::ByKey(const std::pair<std::uint64_t, double>& a, const std::pair<std::uint64_t, double>& b) noexcept {
  return a.first < b.first;
}

SampleOutcome RunSample(const config::ControllerConfig& config, const runtime::SupervisorOptions& task,
                        const Sample& sample) {
  runtime::SupervisorOptions t = task;
  if (sample.has_kick) t.kick = sample.kick;
  runtime::Supervisor supervisor;
  supervisor.Configure(config, t);
  SampleOutcome out;
  out.index = sample.index;
  out.seed = sample.seed;
  out.values = sample.values;
  // The bars where this sample's ladder really is; a draw that cannot be flown fails unrun.
  const std::vector<world::Point> bars = PerturbBars(sample, runtime::TaskBars(config, t.rungs), t.start);
  if (const std::string problem = DrawnLadderProblem(bars, sample.plant.l1 + sample.plant.l2); !problem.empty()) {
    out.outcome = runtime::Outcome::kMissedBar;
    out.reason = problem;
    out.miss = kNaN;
    return out;
  }
  runtime::SimulatedRobot robot(sample.plant, sample.plant_b, bars, t.start, sample.robot);
  ObservedRobot observed(robot, bars, sample.packet_loss, sample.seed);
  runtime::RunOptions run;
  run.max_time = t.start == runtime::TaskStart::kHanging ? 60.0 : 30.0;
  run.seed = sample.seed;
  const runtime::RunResult r = runtime::RunTask(supervisor, config, observed, run);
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

VerifyResult Verify(const config::ControllerConfig& config, const model::RobotModel& plant, const Uncertainty& u,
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
  nominal_model.parameters = plant.parameters;
  nominal_model.pivot_b = plant.pivot_b;
  const runtime::SimulatedRobotOptions nominal_robot = runtime::SimulatedRobotOptionsFor(config, nominal_model, 1);
  const config::Kick* kick = config.swingup ? config::KickOf(*config.swingup) : nullptr;
  const auto draw = [&](long i) {
    return DrawSample(u, options.first_sample + static_cast<std::uint64_t>(i), plant.parameters, nominal_robot, kick,
                      plant.pivot_b ? &*plant.pivot_b : nullptr);
  };
  // A distribution that cannot be drawn is an input error before anything runs: the first
  // samples are drawn here (each sample is drawn again, from its own seed, when a thread takes it).
  for (long i = 0; i < std::min<long>(options.samples, 256); ++i) (void)draw(i);
  const auto wall_start = std::chrono::steady_clock::now();
  // On this process's threads, or across MPI ranks (study/distributed.h), resumed from the
  // results file: each sample's outcome travels as text and is taken in index order.
  ResultsSpec file;
  if (!options.results_path.empty()) {
    file.path = options.results_path;
    file.header = ResultsHeader("verify", ResultsKey(config, plant, u, options));
    file.inputs = "the config, the uncertainty file, the robot's model, the task or the sample range";
  }
  Statistics statistics;
  VerifyResult result;
  result.work = RunResumable(
      options.samples, options.threads, file, [&](long i) { return Serialize(RunSample(config, task, draw(i))); },
      [&](long, const std::string& bytes) {
        const SampleOutcome row = Deserialize(bytes);
        statistics.Add(row);
        if (options.on_sample) options.on_sample(row);
      },
      progress, options.hooks);
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  statistics.Into(result);
  return result;
}

}  // namespace brachio::study
