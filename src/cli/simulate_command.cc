// `brachio simulate`: one run of the plant under a control law or an open-loop voltage.
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "brachio/common/error.h"
#include "brachio/common/exit_status.h"
#include "brachio/config/controller_config.h"
#include "brachio/io/atomic_file.h"
#include "brachio/control/voltage_source.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/report.h"
#include "brachio/sim/simulator.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct SimulateOptions {
  std::string config;
  int rung = 1;
  std::string model;
  std::string controller_model;
  std::string controller;
  std::optional<double> omega;
  std::optional<double> ke;
  std::optional<double> energy_ratio;
  std::optional<std::string> pumping;
  std::vector<std::string> law_fields;
  std::string voltage;
  std::string start;
  std::string initial;
  std::optional<double> kick_speed;
  std::optional<double> kick_voltage;
  std::optional<double> kick_duration;
  double duration = 2.0;
  std::vector<std::string> bars;
  std::optional<double> tolerance;
  bool keep_going = false;
  bool ignore_joint_limit = false;
  double output_rate = 1000.0;
  double rtol = 1e-9;
  double atol = 1e-9;
  std::string method = sim::OdeMethodName(sim::IntegratorOptions{}.method);
  std::string output;
  std::string plot;
  bool json = false;
};

std::vector<double> ParseNumbers(const std::string& text, std::size_t count, const std::string& flag,
                                 const std::vector<Unit>& units, const std::string& expected) {
  const std::vector<double> values = ParseQuantityList(text, ',', flag, units, expected);
  if (values.size() != count) throw InputError(flag, "", fmt::format("'{}': expected {}", text, expected));
  return values;
}

void RequirePositive(const std::optional<double>& v, const char* flag, const char* what) {
  if (!v) throw InputError(flag, "", fmt::format("missing (expected {})", what));
  if (!(*v > 0.0) || !std::isfinite(*v)) {
    throw InputError(flag, "", fmt::format("must be > 0 (expected {}), got {}", what, FormatNumber(*v)));
  }
}

// Builds what drives the elbow from the options. Validates everything before any run: a law
// from flags is checked by its config's own description (config/law_config.h), errors naming
// the flag that set the field.
std::shared_ptr<const control::VoltageSource> MakeSource(const SimulateOptions& o,
                                                         const model::RobotModel& controller_model,
                                                         const std::optional<config::ControllerConfig>& cfg) {
  if (!o.controller.empty() && !o.voltage.empty()) {
    throw InputError("--voltage", "", "give either --controller or --voltage, not both");
  }
  if (cfg && (!o.controller.empty() || !o.voltage.empty() || o.omega || o.ke || !o.law_fields.empty())) {
    throw InputError("--config", "", "the config sets the law: give --config or --controller/--voltage/--omega/--ke, not both");
  }
  std::shared_ptr<const control::VoltageSource> source;
  if (cfg) {
    // A swing-up config runs its swing-up law (after its kick); a ladder config the rung's law.
    const config::LawConfig law = cfg->swingup ? *cfg->swingup : cfg->RungLaw(static_cast<std::size_t>(o.rung - 1));
    source = std::make_shared<control::LawVoltage>(config::MakeLaw(law, controller_model.parameters));
    const config::Kick* kick = config::KickOf(law);
    if (kick && !o.kick_voltage && !o.kick_speed) source = std::make_shared<control::PulseThen>(kick->voltage, kick->duration, source);
  } else if (!o.voltage.empty()) {
    if (o.omega || o.ke || !o.law_fields.empty()) {
      throw InputError("--omega", "", "--omega/--ke/--law-field need --controller ladder|swingup");
    }
    source = control::ParseVoltageSpec(o.voltage, "--voltage");
  } else if (!o.controller.empty()) {
    // Any law by its kind: the convenience flags and each --law-field set the law's fields as a
    // config file would; the rest keep the law's defaults, and an unset field a law needs is
    // reported as missing, naming its flag.
    const std::string origin = "--controller " + o.controller;
    std::vector<std::pair<std::string, std::string>> fields;
    FieldFlags flags(origin);
    flags.Map("kind", "--controller");
    const auto give = [&](const std::string& field, const std::string& value, const std::string& flag) {
      fields.emplace_back(field, value);
      flags.Map(field, flag);
    };
    if (o.omega) give("omega", FormatQuantity(*o.omega, Unit::kRadianPerSecond), "--omega");
    if (o.ke) give("ke", FormatQuantity(*o.ke, Unit::kSecondPerRadian2), "--ke");
    if (o.energy_ratio) give("energy_ratio", FormatQuantity(*o.energy_ratio, Unit::kDimensionless), "--energy-ratio");
    if (o.pumping) give("pumping", *o.pumping, "--pumping");
    for (const std::string& assignment : o.law_fields) {
      const auto eq = assignment.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw InputError("--law-field", "", fmt::format("'{}': expected FIELD=VALUE with its unit (ke=0.47 s/rad^2)", assignment));
      }
      give(assignment.substr(0, eq), assignment.substr(eq + 1), "--law-field " + assignment.substr(0, eq));
    }
    const std::vector<std::pair<const char*, const char*>> flag_of = {
        {"omega", "--omega"}, {"ke", "--ke"}, {"energy_ratio", "--energy-ratio"}, {"pumping", "--pumping"}};
    const config::LawConfig law = flags.Translate([&] {
      try {
        return config::LawFromFields(o.controller, fields, controller_model, origin);
      } catch (const InputError& e) {
        // A field no flag set is one the law needs and has no usable default: missing.
        const bool given = std::any_of(fields.begin(), fields.end(), [&](const auto& f) { return f.first == e.field(); });
        if (e.source() != origin || given || e.field() == "kind") throw;
        std::string flag = "--law-field " + e.field() + "=VALUE";
        for (const auto& [field, f] : flag_of) {
          if (e.field() == field) flag = f;
        }
        throw InputError(flag, "", fmt::format("missing: the {} law's default {}", o.controller, e.message()));
      }
    });
    source = std::make_shared<control::LawVoltage>(config::MakeLaw(law, controller_model.parameters));
  } else {
    throw InputError("--controller", "", "missing: give --controller ladder|swingup or --voltage SPEC");
  }
  if (o.kick_voltage || o.kick_duration) {
    if (!o.kick_voltage) throw InputError("--kick-voltage", "", "missing (--kick-duration needs it), expected volts");
    RequirePositive(o.kick_duration, "--kick-duration", "the kick pulse length in s");
    if (!std::isfinite(*o.kick_voltage)) throw InputError("--kick-voltage", "", "must be finite");
    source = std::make_shared<control::PulseThen>(*o.kick_voltage, *o.kick_duration, source);
  }
  return source;
}

model::State MakeStart(const SimulateOptions& o, const model::Parameters& plant,
                       std::vector<model::Vector2>& bars, std::string& description) {
  if (!o.start.empty() && !o.initial.empty()) {
    throw InputError("--initial", "", "give either --start or --initial, not both");
  }
  model::State x = model::State::Zero();
  if (!o.initial.empty()) {
    const auto v = ParseNumbers(o.initial, 4, "--initial", kStateUnits, "theta1,theta2,theta1_dot,theta2_dot (rad, rad/s)");
    x << v[0], v[1], v[2], v[3];
    model::RequirePlausibleState(x, "--initial", "");
    description = "initial state given";
  } else if (o.start.empty() || o.start == "hanging") {
    description = "hanging at rest";
  } else if (o.start.rfind("ladder:", 0) == 0) {
    const double d = ParseNumbers(o.start.substr(7), 1, "--start", {Unit::kMeter}, "ladder:D with D in m")[0];
    model::RequireReachable(plant, d, "--start", "");
    x = model::LadderStartState(plant, d);
    if (bars.empty()) bars.emplace_back(d, 0.0);  // the next rung, at the pivot's height
    description = fmt::format("ladder start, bars {} m apart", d);
  } else {
    throw InputError("--start", "", fmt::format("'{}': expected ladder:D or hanging", o.start));
  }
  if (o.kick_speed) {
    if (!std::isfinite(*o.kick_speed)) throw InputError("--kick-speed", "", "must be finite (rad/s)");
    if (o.kick_voltage) throw InputError("--kick-speed", "", "give either --kick-speed or --kick-voltage, not both");
    x = sim::ApplyElbowImpulse(plant, x, *o.kick_speed);
    description += fmt::format(", elbow impulse to theta_dot = {} rad/s", *o.kick_speed);
  }
  return x;
}

// The inputs a run reads: the config (when given), the plant and the model the law cancels.
struct SimulateInputs {
  std::optional<config::ControllerConfig> cfg;
  model::RobotModel plant;
  model::RobotModel controller_model;
};

// What a run simulates, built from the options and inputs: the elbow's input, the start state
// and how it was chosen, the simulation's options (the bars among them).
struct Simulation {
  std::shared_ptr<const control::VoltageSource> source;
  model::State x0 = model::State::Zero();
  std::string start_description;
  sim::SimulationOptions options;
};

// Loads the config, the plant (default: the config's model, else table1) and the controller's
// model (default: the config's, else the plant). Throws InputError for a bad file or a flag
// that contradicts the config.
SimulateInputs ReadInputs(const SimulateOptions& o) {
  SimulateInputs in;
  if (!o.config.empty()) {
    in.cfg = config::LoadConfig(o.config);
    if (o.rung < 1 || o.rung > static_cast<int>(in.cfg->rungs.size())) {
      throw InputError("--rung", "", fmt::format("{}: expected 1 to {} (the config's rungs)", o.rung, in.cfg->rungs.size()));
    }
    if (!o.controller_model.empty()) {
      throw InputError("--controller-model", "", "the config holds the controller's model; drop --controller-model");
    }
  }
  in.plant = !o.model.empty() ? LoadModelFor("--model", o.model)
                              : (in.cfg ? in.cfg->model : LoadModelFor("--model", "table1"));
  in.controller_model = in.cfg ? in.cfg->model
                               : (o.controller_model.empty() ? in.plant
                                                             : LoadModelFor("--controller-model", o.controller_model));
  return in;
}

// The elbow's input, the bars and the start state: a config without --start/--initial starts
// where its law does (a swing-up hanging, toward the bar ahead; a ladder on its rung's bars).
// Throws InputError for a bad source, bar or start, or a start at or beyond the theta2 limit.
Simulation BuildSimulation(const SimulateOptions& o, const SimulateInputs& in) {
  Simulation s;
  s.source = MakeSource(o, in.controller_model, in.cfg);
  for (const std::string& bar : o.bars) {
    const auto v = ParseNumbers(bar, 2, "--bar", {Unit::kMeter}, "X,Y (m, relative to the pivot)");
    s.options.bars.emplace_back(v[0], v[1]);
  }
  SimulateOptions resolved = o;
  const bool config_start = in.cfg && o.start.empty() && o.initial.empty();
  if (config_start && in.cfg->swingup) {
    resolved.start = "hanging";  // a swing-up starts hanging and swings toward bar 1
    const world::Point bar = world::SwingUpSwing(in.cfg->ladder).TargetOffset();
    if (s.options.bars.empty()) s.options.bars.emplace_back(bar.x, bar.y);
  }
  if (config_start && !in.cfg->swingup) {
    // Rung I starts from the pose the robot has there: its hands on bars I - 1 and I, aiming at I + 1.
    const world::Swing swing = world::RungSwing(in.cfg->ladder, static_cast<std::size_t>(o.rung - 1));
    const world::Point rear = swing.RearOffset(), target = swing.TargetOffset();
    model::RequireReachable(in.plant.parameters, world::Distance(swing.rear, swing.pivot), o.config, "ladder");
    s.x0 = model::TwoBarPose(in.plant.parameters, model::AsVector(rear));
    if (s.options.bars.empty()) s.options.bars.emplace_back(target.x, target.y);
    s.start_description =
        fmt::format("rung {} of the config: on bars {:.4g} m apart, the next {:.4g} m ahead{}", o.rung,
                    std::hypot(rear.x, rear.y), target.x,
                    target.y == 0.0 ? std::string(" at the same height") : fmt::format(", {:+.4g} m up", target.y));
  } else {
    s.x0 = MakeStart(resolved, in.plant.parameters, s.options.bars, s.start_description);
  }
  if (std::abs(s.x0[1]) >= in.plant.limits.theta2) {
    throw InputError(o.initial.empty() ? "--start" : "--initial", "",
                     fmt::format("theta2 = {} rad starts at or beyond the model's limit of {} rad", FormatNumber(s.x0[1]),
                                 FormatNumber(in.plant.limits.theta2)));
  }
  return s;
}

// The simulation's run options from the flags (capture tolerance default: the config's, else
// 0.02 m), checked as SimulationOptions' own fields, errors naming the flags. Throws InputError.
void SetRunOptions(const SimulateOptions& o, const SimulateInputs& in, sim::SimulationOptions& options) {
  options.t_final = o.duration;
  options.capture_tolerance = o.tolerance ? *o.tolerance : (in.cfg ? in.cfg->capture_tolerance : 0.02);
  options.stop_at_capture = !o.keep_going;
  options.stop_at_joint_limit = !o.ignore_joint_limit;
  options.output_rate = o.output_rate;
  options.theta2_limit = in.plant.limits.theta2;
  options.integrator.rtol = o.rtol;
  options.integrator.atol = o.atol;
  if (!sim::ParseOdeMethod(o.method.c_str(), &options.integrator.method)) {
    throw InputError("--method", "",
                     fmt::format("'{}': expected dopri5, adams, bdf, arkode-dopri5, arkode-verner65 or arkode-fehlberg78",
                                 o.method));
  }
  FieldFlags flags(sim::kSimulationOptionsSource);
  flags.Map("t_final", "--duration");
  flags.Map("capture_tolerance", "--tolerance");
  flags.Map("output_rate", "--output-rate");
  flags.Map("rtol", "--rtol");
  flags.Map("atol", "--atol");
  flags.Translate([&] { sim::ValidateOptions(options); });
}

// Where the run's samples go as it produces them, in bounded memory whatever --duration: the
// -o CSV streamed into a temporary file beside it (sim::TrajectoryCsvWriter, one batch of rows
// held), and the samples --plot draws (sim::DecimatedTrajectory, at most 20,000 kept). With
// neither, the samples are counted and dropped. The temporary becomes the output only for a
// run that succeeded; otherwise, or on an error, it is removed and nothing is written.
class TrajectoryOutputs final : public sim::SampleSink {
 public:
  TrajectoryOutputs(const SimulateOptions& o, const model::Parameters& plant) : o_(o), plant_(plant) {
    if (!o.plot.empty()) plot_.emplace();
    if (o.output.empty()) return;
    lock_ = io::OutputLock(o.output);  // held from the first row to the rename
    temporary_ = io::TemporaryPathFor(o.output);
    file_.open(temporary_, std::ios::binary | std::ios::trunc);
    if (!file_) throw InputError(o.output, "", "cannot write: " + std::string(std::strerror(errno)));
    csv_.emplace(plant, file_, o.output);
  }
  ~TrajectoryOutputs() override {
    if (temporary_.empty()) return;
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
  TrajectoryOutputs(const TrajectoryOutputs&) = delete;
  TrajectoryOutputs& operator=(const TrajectoryOutputs&) = delete;

  void Consume(const sim::Sample* samples, std::size_t count) override {
    if (csv_) csv_->Consume(samples, count);
    if (plot_) plot_->Consume(samples, count);
  }

  // The figure first (it is the output that can still fail, gnuplot, and then no CSV is left),
  // then the CSV moved into place. Only for a run that succeeded.
  void Write(const Simulation& s, const std::string& plant_name, const sim::SimulationResult& result) {
    if (plot_) {
      sim::PlotTrajectory(plant_, plot_->Samples(), result.events, o_.plot,
                          fmt::format("{} on {}: {}", s.source->Describe(), plant_name, s.start_description));
    }
    if (!csv_) return;
    file_.close();
    if (!file_) throw InputError(o_.output, "", "write failed (disk full?)");
    const std::string temporary = std::move(temporary_);
    temporary_.clear();
    io::CommitOutput(temporary, o_.output);
  }

 private:
  const SimulateOptions& o_;
  const model::Parameters& plant_;
  io::OutputLock lock_;
  std::string temporary_;  // the CSV being streamed, until it is moved into place
  std::ofstream file_;
  std::optional<sim::TrajectoryCsvWriter> csv_;
  std::optional<sim::DecimatedTrajectory> plot_;
};

// A run that writes many rows says so before it starts, with the size it will take.
void StateLongOutput(const SimulateOptions& o, const sim::SimulationOptions& options) {
  const double rows = options.t_final * options.output_rate + 2.0;
  if (o.output.empty() || rows < 1e6) return;
  std::cerr << fmt::format("brachio simulate: up to {} rows streamed to {} (about {:.3g} MB of CSV)\n",
                           static_cast<long>(rows), o.output, rows * sim::kTrajectoryCsvBytesPerRow * 1e-6);
}

// The task's verdict (README, "Exit codes"): with a target bar (from --bar, the config's rung or
// a ladder start) the task is to capture one; without, only to run through.
struct TaskVerdict {
  const char* outcome = "";  // captured, missed, no_target or run_failed
  std::string reason;
  bool failed = false;       // kExitTaskFailed
};

TaskVerdict JudgeTask(const sim::SimulationOptions& options, const sim::SimulationResult& result) {
  if (!result.ok()) return {"run_failed", fmt::format("the run failed: {}", result.message), true};
  if (options.bars.empty()) return {"no_target", "no target bar (--bar, --config or --start ladder:D)", false};
  if (const sim::Event* c = result.FirstCapture()) {
    return {"captured", fmt::format("bar {} captured at t = {:.6f} s", c->index, c->t), false};
  }
  std::size_t closest = 0;
  for (std::size_t b = 1; b < options.bars.size(); ++b) {
    if (result.closest_approach[b] < result.closest_approach[closest]) closest = b;
  }
  return {"missed",
          fmt::format("no bar captured (closest approach {:.6f} m to bar {}, tolerance {} m; the run ended at {})",
                      result.closest_approach[closest], closest, FormatNumber(options.capture_tolerance),
                      sim::SimulationStatusName(result.status)),
          true};
}

// The --json summary on stdout: the simulation's summary, the task's verdict, the models, input,
// start and the files written.
void PrintJsonSummary(const SimulateOptions& o, const SimulateInputs& in, const Simulation& s,
                      const sim::SimulationResult& result, const TaskVerdict& task) {
  nlohmann::json j = sim::SummaryJson(in.plant, result, s.options);
  j["task"] = {{"outcome", task.outcome}, {"reason", task.reason}};
  j["model"] = in.plant.name;
  j["controller_model"] = in.controller_model.name;
  j["input"] = s.source->Describe();
  j["start"] = s.start_description;
  if (!o.output.empty() && result.ok()) j["output"] = o.output;
  if (!o.plot.empty() && result.ok()) j["plot"] = o.plot;
  std::cout << j.dump(2) << "\n";
}

// The text summary on stdout: result, capture, closest approaches, final state, peaks against
// the limits, energy, the integrator's work and the files written.
void PrintTextSummary(const SimulateOptions& o, const SimulateInputs& in, const Simulation& s,
                      const sim::SimulationResult& result, const TaskVerdict& task) {
  const model::RobotModel& plant = in.plant;
  const sim::SimulationOptions& options = s.options;
  std::cout << fmt::format("brachio simulate: {} on {} (controller model {})\n", s.source->Describe(), plant.name,
                           in.controller_model.name);
  std::cout << fmt::format("  start      {}\n", s.start_description);
  std::cout << fmt::format("  result     {} at t = {:.6f} s: {}\n", sim::SimulationStatusName(result.status),
                           result.t_end, result.message);
  if (const sim::Event* c = result.FirstCapture()) {
    std::cout << fmt::format("  capture    bar {} at ({:.3f}, {:.3f}) m, t = {:.6f} s, gripper speed {:.4f} m/s\n", c->index,
                             options.bars[static_cast<std::size_t>(c->index)][0],
                             options.bars[static_cast<std::size_t>(c->index)][1], c->t, c->gripper_velocity.norm());
  }
  for (std::size_t b = 0; b < options.bars.size(); ++b) {
    std::cout << fmt::format("  bar {}      closest approach {:.6f} m at t = {:.6f} s (tolerance {} m)\n", b,
                             result.closest_approach[b], result.closest_approach_time[b], options.capture_tolerance);
  }
  const model::State& x = result.final_state;
  std::cout << fmt::format("  final      theta1 {:+.6f} rad, theta2 {:+.6f} rad, rates {:+.5f}, {:+.5f} rad/s\n", x[0],
                           x[1], x[2], x[3]);
  std::cout << fmt::format("  peaks      |v_r| {:.3f} V (limit {} V{}), |theta2_dot| {:.3f} rad/s (limit {:.3f}{})\n",
                           result.peak_voltage, plant.limits.voltage,
                           result.peak_voltage > plant.limits.voltage ? ", EXCEEDED" : "", result.peak_elbow_speed,
                           plant.limits.elbow_speed,
                           result.peak_elbow_speed > plant.limits.elbow_speed ? ", EXCEEDED" : "");
  std::cout << fmt::format("  energy     actuator work {:.6f} J, friction loss {:.6f} J\n", result.actuator_work,
                           result.friction_loss);
  std::cout << fmt::format("  integrator {}, {} steps, {} RHS evaluations, {} resets, {:.3f} ms wall ({:.0f}x real time)\n",
                           sim::OdeMethodName(options.integrator.method), result.stats.steps, result.stats.rhs_evaluations, result.stats.resets,
                           1e3 * result.stats.wall_seconds,
                           result.stats.wall_seconds > 0 ? result.t_end / result.stats.wall_seconds : 0.0);
  std::cout << fmt::format("  task       {}: {}\n", task.outcome, task.reason);
  if (result.ok()) {
    if (!o.output.empty()) std::cout << fmt::format("  wrote      {} ({} samples)\n", o.output, result.stats.samples);
    if (!o.plot.empty()) std::cout << fmt::format("  wrote      {}\n", o.plot);
  }
}

int Run(const SimulateOptions& o) {
  // Everything is read and checked before the run; outputs are written only after it.
  const SimulateInputs in = ReadInputs(o);
  Simulation s = BuildSimulation(o, in);
  RequireOutputDirectory(o.output, "--output");
  RequireOutputDirectory(o.plot, "--plot");
  SetRunOptions(o, in, s.options);
  if (!o.plot.empty()) {
    io::TerminalFor(o.plot, "--plot");
    if (!io::GnuplotAvailable()) throw InputError("--plot", "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }

  TrajectoryOutputs outputs(o, in.plant.parameters);
  StateLongOutput(o, s.options);
  const sim::SimulationResult result = sim::Simulate(in.plant.parameters, *s.source, s.x0, s.options, outputs);

  if (result.ok()) outputs.Write(s, in.plant.name, result);  // a missed bar's trajectory too: it shows why
  const TaskVerdict task = JudgeTask(s.options, result);
  if (o.json) {
    PrintJsonSummary(o, in, s, result, task);
  } else {
    PrintTextSummary(o, in, s, result, task);
  }
  if (!result.ok()) std::cerr << fmt::format("brachio simulate: run failed: {}\n", result.message);
  return task.failed ? kExitTaskFailed : kExitCompleted;
}

}  // namespace

Runner AddSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate the robot under a control law or an open-loop voltage");
  cmd->add_option("--config", o->config, "run the law of a controller config (from brachio design)");
  cmd->add_option("--rung", o->rung, "with --config: which rung's omega to use (1-based)")->capture_default_str();
  cmd->add_option("--model", o->model, "plant model: preset name or YAML path (default: the config's model, else table1)");
  cmd->add_option("--controller-model", o->controller_model, "model the law cancels (default: the plant's)");
  cmd->add_option("--controller", o->controller, "a law kind: ladder (eq. 8) or swingup (eq. 9)");
  AddQuantityOption(cmd, "--omega", o->omega, Unit::kRadianPerSecond, "target frequency omega, rad/s");
  AddQuantityOption(cmd, "--ke", o->ke, Unit::kSecondPerRadian2, "swing-up energy gain K_e, s/rad^2");
  cmd->add_option("--energy-ratio", o->energy_ratio, "swing-up E* = R * (1/2) omega^2 (pi/2)^2 (default 1.1)");
  cmd->add_option("--pumping", o->pumping, "velocity (eq. 9, default) or printed-eq10 (comparison only)");
  cmd->add_option("--law-field", o->law_fields, "FIELD=VALUE: any field of the --controller law, with its unit (repeatable)");
  cmd->add_option("--voltage", o->voltage, "open-loop input: zero | step:V | sin:V,HZ | FILE.csv");
  cmd->add_option("--start", o->start, "ladder:D (both hands on bars D m apart) or hanging");
  cmd->add_option("--initial", o->initial, "theta1,theta2,theta1_dot,theta2_dot (rad, rad/s)");
  AddQuantityOption(cmd, "--kick-speed", o->kick_speed, Unit::kRadianPerSecond, "ideal elbow impulse leaving theta_dot = S rad/s");
  AddQuantityOption(cmd, "--kick-voltage", o->kick_voltage, Unit::kVolt, "voltage pulse V before the controller starts");
  AddQuantityOption(cmd, "--kick-duration", o->kick_duration, Unit::kSecond, "length of the voltage pulse, s");
  AddQuantityOption(cmd, "--duration", o->duration, Unit::kSecond, "end time, s");
  cmd->add_option("--bar", o->bars, "target bar X,Y in m relative to the pivot (repeatable)");
  AddQuantityOption(cmd, "--tolerance", o->tolerance, Unit::kMeter, "capture tolerance, m (default: the config's, else 0.02)");
  cmd->add_flag("--no-stop-at-capture", o->keep_going, "keep simulating after a capture");
  cmd->add_flag("--no-stop-at-joint-limit", o->ignore_joint_limit,
                "record reaching the model's theta2 limit as an event but keep simulating");
  AddQuantityOption(cmd, "--output-rate", o->output_rate, Unit::kHertz, "trajectory samples per second, Hz");
  cmd->add_option("--rtol", o->rtol, "relative tolerance of the integrator (--method, default dopri5)")
      ->capture_default_str();
  cmd->add_option("--atol", o->atol, "absolute tolerance of the integrator (--method, default dopri5)")
      ->capture_default_str();
  cmd->add_option("--method", o->method, "dopri5 (default), adams, bdf, arkode-dopri5, arkode-verner65, arkode-fehlberg78")->capture_default_str();
  cmd->add_option("-o,--output", o->output, "write the trajectory CSV here");
  cmd->add_option("--plot", o->plot, "write a figure (.svg or .png) here");
  cmd->add_flag("--json", o->json, "print a JSON summary on stdout");
  return [o] { return Run(*o); };
}

}  // namespace brachio::cli
