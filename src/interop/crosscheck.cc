#include "brachio/interop/crosscheck.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "brachio/common/error.h"
#include "brachio/interop/export.h"
#include "brachio/sim/simulator.h"
#include "interop/mujoco_adapter_internal.h"

namespace brachio::interop {
namespace {

using Clock = std::chrono::steady_clock;
using internal::MujocoPlant;

constexpr double kReferenceTolerance = 1e-12;
// The reference: CVODES's Adams method, whose orders up to 12 suit a tolerance this tight.
constexpr sim::OdeMethod kReferenceMethod = sim::OdeMethod::kAdams;

struct Samples {
  std::vector<model::State> x;  // at k * interval, k = 0..count
  double energy_residual = 0.0;
  double seconds = 0.0;
  bool ok = true;
  std::string message;
};

// brachio's run, sampled at every multiple of the interval.
Samples RunBrachio(const model::Parameters& p, const control::VoltageSource& source, const model::State& x0,
                   const CrosscheckOptions& o, double rtol, sim::OdeMethod method, std::size_t count,
                   std::string* status) {
  sim::SimulationOptions so;
  so.t_final = o.duration;
  so.integrator.method = method;
  so.integrator.rtol = rtol;
  so.integrator.atol = rtol;
  so.output_rate = 1.0 / o.sample_interval;
  so.stop_at_capture = false;
  so.stop_at_joint_limit = false;
  so.theta2_limit = 0.0;
  const auto start = Clock::now();
  const sim::SimulationResult r = sim::Simulate(p, source, x0, so);
  Samples s;
  s.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (status != nullptr) *status = sim::SimulationStatusName(r.status);
  if (!r.ok()) {
    s.ok = false;
    s.message = "brachio: " + r.message;
    return s;
  }
  std::map<long, model::State> by_index;
  for (const sim::Sample& sample : r.trajectory) {
    const double k = sample.t / o.sample_interval;
    const long i = std::lround(k);
    if (std::abs(k - static_cast<double>(i)) < 1e-7) by_index[i] = sample.x;
  }
  for (std::size_t k = 0; k <= count; ++k) {
    const auto it = by_index.find(static_cast<long>(k));
    if (it == by_index.end()) {
      s.ok = false;
      s.message = fmt::format("brachio: no sample at t = {} s", FormatNumber(static_cast<double>(k) * o.sample_interval));
      return s;
    }
    s.x.push_back(it->second);
  }
  s.energy_residual = model::MechanicalEnergy(p, r.final_state) - model::MechanicalEnergy(p, x0) -
                      (r.actuator_work - r.friction_loss);
  return s;
}

// MuJoCo's run at `step`; with `energy`, the energy balance by the trapezoid rule (which costs an
// extra forward evaluation per step, so the timed runs leave it out).
Samples RunMujoco(MujocoPlant& plant, const model::Parameters& p, const control::VoltageSource& source,
                  const model::State& x0, double step, double interval, std::size_t count, bool energy) {
  plant.set_timestep(step);
  plant.Reset(x0, &source);
  const long per_sample = std::lround(interval / step);
  Samples s;
  s.x.reserve(count + 1);
  s.x.push_back(x0);
  double work = 0.0;
  double power = energy ? plant.Power() : 0.0;
  const auto start = Clock::now();
  for (std::size_t k = 1; k <= count; ++k) {
    for (long i = 0; i < per_sample; ++i) {
      if (!plant.Step()) {
        s.ok = false;
        s.message = fmt::format("MuJoCo warned (a bad state) at t = {} s", FormatNumber(plant.time()));
        return s;
      }
      if (energy) {
        const double next = plant.Power();
        work += 0.5 * step * (power + next);
        power = next;
      }
    }
    const model::State x = plant.state();
    if (!x.allFinite()) {
      s.ok = false;
      s.message = fmt::format("MuJoCo's state is not finite at t = {} s", FormatNumber(plant.time()));
      return s;
    }
    s.x.push_back(x);
  }
  s.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (energy) s.energy_residual = model::MechanicalEnergy(p, s.x.back()) - model::MechanicalEnergy(p, x0) - work;
  return s;
}

double Difference(const Samples& a, const Samples& b, double* theta1 = nullptr, double* theta2 = nullptr,
                  std::size_t* at = nullptr) {
  double worst = 0.0, w1 = 0.0, w2 = 0.0;
  for (std::size_t k = 0; k < std::min(a.x.size(), b.x.size()); ++k) {
    const double d1 = std::abs(a.x[k][0] - b.x[k][0]), d2 = std::abs(a.x[k][1] - b.x[k][1]);
    w1 = std::max(w1, d1);
    w2 = std::max(w2, d2);
    if (std::max(d1, d2) > worst) {
      worst = std::max(d1, d2);
      if (at != nullptr) *at = k;
    }
  }
  if (theta1 != nullptr) *theta1 = w1;
  if (theta2 != nullptr) *theta2 = w2;
  return worst;
}

// The number of samples after the initial one; throws InputError for a duration or step that
// the sample interval does not fit.
std::size_t SampleCount(const CrosscheckOptions& o) {
  if (!(o.duration > 0.0) || o.duration > 60.0) {
    throw InputError("--duration", "", fmt::format("must be > 0 and <= 60 s, got {}", FormatNumber(o.duration)));
  }
  if (!(o.step >= 1e-6) || o.step > o.sample_interval) {
    throw InputError("--step", "", fmt::format("must be in [1e-6, {}] s, got {}", FormatNumber(o.sample_interval),
                                               FormatNumber(o.step)));
  }
  const double per = o.sample_interval / o.step;
  if (std::abs(per - std::round(per)) > 1e-9 * per) {
    throw InputError("--step", "", fmt::format("{} s does not divide the {} s sample interval (expected 1e-4, 2e-4, "
                                               "5e-4, ...)", FormatNumber(o.step), FormatNumber(o.sample_interval)));
  }
  const double samples = o.duration / o.sample_interval;
  if (std::abs(samples - std::round(samples)) > 1e-9 * samples) {
    throw InputError("--duration", "", fmt::format("must be a multiple of the {} s sample interval, got {}",
                                                   FormatNumber(o.sample_interval), FormatNumber(o.duration)));
  }
  return static_cast<std::size_t>(std::llround(samples));
}

// What both engines run: the model (without Coulomb friction unless asked), the input, the
// initial states and the number of samples.
struct Setup {
  model::RobotModel model;
  std::shared_ptr<const control::VoltageSource> source;
  std::vector<model::State> initial;
  std::size_t count = 0;
};

// The setup from the options; throws InputError for bad options.
Setup PrepareSetup(const model::RobotModel& model, const CrosscheckOptions& o) {
  Setup s;
  s.count = SampleCount(o);
  s.model = model;
  if (!o.coulomb) s.model.parameters.c1 = s.model.parameters.c2 = 0.0;
  // Both engines compare eq. (7), armature and centre-of-mass offsets included; the drive's lag
  // is a state of the runtime's plant (sim::HeldVoltagePlant), not of brachio's simulator.
  s.model.parameters.Td = 0.0;
  const model::Parameters& p = s.model.parameters;
  s.source = o.voltage ? o.voltage : std::make_shared<control::ZeroVoltage>();
  s.initial = o.initial.empty() ? DefaultCrosscheckStates(p) : o.initial;
  for (const model::State& x : s.initial) model::RequirePlausibleState(x, "--initial", "");
  for (const double offset : {o.com_offset1, o.com_offset2}) {
    if (!std::isfinite(offset) || std::abs(offset) > std::max(p.l1, p.l2)) {
      throw InputError("--com-offsets", "", fmt::format("{} m: expected offsets within the link length", FormatNumber(offset)));
    }
  }
  return s;
}

// MuJoCo's plant of the model exported to MJCF at the step, without limits, with the options'
// centre-of-mass offsets added to the model's own. Throws what MuJoCo's loader throws.
std::unique_ptr<MujocoPlant> LoadMujoco(const model::RobotModel& m, const CrosscheckOptions& o) {
  ExportOptions eo;
  eo.timestep = o.step;
  eo.coulomb = o.coulomb;
  eo.limits = false;
  eo.com_offset1 = o.com_offset1;
  eo.com_offset2 = o.com_offset2;
  return std::make_unique<MujocoPlant>(ToMjcf(m, eo));
}

// One run from `x0` in both engines, compared sample by sample; `reference` is brachio's run.
CrosscheckRun CompareRun(MujocoPlant& plant, const Setup& s, const model::State& x0, const CrosscheckOptions& o,
                         Samples& reference) {
  const model::Parameters& p = s.model.parameters;
  CrosscheckRun run;
  run.initial = x0;
  reference = RunBrachio(p, *s.source, x0, o, kReferenceTolerance, kReferenceMethod, s.count, &run.brachio_status);
  const Samples& b = reference;
  const Samples mj = RunMujoco(plant, p, *s.source, x0, o.step, o.sample_interval, s.count, true);
  run.ok = b.ok && mj.ok;
  run.message = !b.ok ? b.message : mj.message;
  if (!run.ok) return run;
  std::size_t at = 0;
  run.max_angle_difference = Difference(b, mj, &run.max_theta1_difference, &run.max_theta2_difference, &at);
  run.time_of_max = static_cast<double>(at) * o.sample_interval;
  run.final_theta1_brachio = b.x.back()[0];
  run.final_theta1_mujoco = mj.x.back()[0];
  run.energy_residual_brachio = b.energy_residual;
  // With centre-of-mass offsets MuJoCo's energy is not brachio's formula's: no residual.
  run.energy_residual_mujoco = o.com_offset1 == 0.0 && o.com_offset2 == 0.0 ? mj.energy_residual : NAN;
  const double e0 = model::MechanicalEnergy(p, x0);
  for (const auto& x : b.x) {
    run.energy_scale = std::max(run.energy_scale, std::abs(model::MechanicalEnergy(p, x) - e0));
    run.max_abs_theta2 = std::max(run.max_abs_theta2, std::abs(x[1]));
  }
  return run;
}

constexpr int kRepetitions = 3;  // each engine's time is the best of these

// Walks MuJoCo down the ladder of steps until one is as close to `reference` as brachio's
// default run (`t.brachio_error`), or until smaller steps stop helping; fills t's MuJoCo fields.
void FindMatchingMujocoStep(MujocoPlant& plant, const Setup& s, const model::State& x0, const CrosscheckOptions& o,
                            const Samples& reference, EngineTiming& t) {
  const model::Parameters& p = s.model.parameters;
  // Steps that divide the sample interval, each about 1.25 times smaller than the last.
  for (const int n : {1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 25, 32, 40, 50, 64, 80, 100, 125, 160, 200, 250, 320,
                      400, 500, 640, 800, 1000}) {
    const double step = o.sample_interval / n;
    double seconds = 1e300;
    Samples mj;
    for (int i = 0; i < kRepetitions; ++i) {
      mj = RunMujoco(plant, p, *s.source, x0, step, o.sample_interval, s.count, false);
      seconds = std::min(seconds, mj.seconds);
    }
    const double error = mj.ok ? Difference(mj, reference) : INFINITY;
    t.ladder.push_back({step, std::isfinite(error) ? error : -1.0, seconds});
    if (error <= t.brachio_error) {
      t.mujoco_step = step;
      t.mujoco_error = error;
      t.mujoco_seconds = seconds;
      return;
    }
    // Two smaller steps that did not bring MuJoCo closer: what is left is the models'
    // difference (Coulomb friction), not the step's, and smaller steps only cost time.
    const std::size_t rungs = t.ladder.size();
    if (rungs >= 3 && t.ladder[rungs - 1][1] >= 0.0 && t.ladder[rungs - 1][1] > 0.7 * t.ladder[rungs - 2][1] &&
        t.ladder[rungs - 2][1] > 0.7 * t.ladder[rungs - 3][1]) {
      t.converges = false;
      return;
    }
  }
}

// Times the first run at matched accuracy: brachio at its default tolerance, MuJoCo at the
// largest step as close to the reference. Returns false when brachio's timed run failed.
bool TimeEngines(MujocoPlant& plant, const Setup& s, const CrosscheckOptions& o, const Samples& reference,
                 EngineTiming& t) {
  const model::State& x0 = s.initial.front();
  Samples b;
  t.brachio_seconds = 1e300;
  for (int i = 0; i < kRepetitions; ++i) {
    b = RunBrachio(s.model.parameters, *s.source, x0, o, t.brachio_rtol, t.brachio_method, s.count, nullptr);
    t.brachio_seconds = std::min(t.brachio_seconds, b.seconds);
  }
  if (!b.ok) return false;
  t.brachio_error = Difference(b, reference);
  FindMatchingMujocoStep(plant, s, x0, o, reference, t);
  return true;
}

}  // namespace

std::vector<model::State> DefaultCrosscheckStates(const model::Parameters& p) {
  model::State swing, ladder, moving;
  swing << 0.5, 0.0, 0.0, 0.0;
  ladder = model::LadderStartState(p, 0.6 * (p.l1 + p.l2));
  moving << 1.0, -0.5, 2.0, -3.0;
  return {swing, ladder, moving};
}

CrosscheckResult Crosscheck(const model::RobotModel& model, const CrosscheckOptions& o) {
  const Setup s = PrepareSetup(model, o);
  CrosscheckResult result;
  result.mujoco_version = MujocoPlant::Version();
  result.step = o.step;
  result.coulomb = o.coulomb;
  result.voltage = s.source->Describe();
  std::unique_ptr<MujocoPlant> plant;
  try {
    plant = LoadMujoco(s.model, o);
  } catch (const std::exception& e) {
    result.ok = false;
    result.message = e.what();
    return result;
  }

  std::vector<Samples> references;
  for (const model::State& x0 : s.initial) {
    Samples reference;
    const CrosscheckRun run = CompareRun(*plant, s, x0, o, reference);
    if (run.ok) {
      result.max_angle_difference = std::max(result.max_angle_difference, run.max_angle_difference);
    } else {
      result.ok = false;
      if (result.message.empty()) result.message = run.message;
    }
    references.push_back(reference);
    result.runs.push_back(run);
  }

  if (o.timing && result.ok) {
    result.timed = TimeEngines(*plant, s, o, references.front(), result.timing);
    plant->set_timestep(o.step);
  }
  return result;
}

}  // namespace brachio::interop
