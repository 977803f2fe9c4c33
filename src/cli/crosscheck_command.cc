// `brachio crosscheck MODEL`: the same passive and open-loop runs in MuJoCo and in brachio.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "brachio/common/exit_status.h"
#include "brachio/control/voltage_source.h"
#include "brachio/interop/crosscheck.h"
#include "brachio/model/dynamics.h"
#include "brachio/sim/integrator_options.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct CrosscheckCliOptions {
  std::string model;
  std::string voltage;
  std::vector<std::string> initial;
  double duration = 3.0;
  double step = 1e-4;
  bool without_coulomb = false;
  bool no_timing = false;
  std::optional<double> goal;
  std::string com_offsets;
  bool json = false;
};

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The engines' options from the command line; throws InputError for a malformed --initial or
// --com-offsets.
interop::CrosscheckOptions EngineOptions(const CrosscheckCliOptions& o) {
  interop::CrosscheckOptions opt;
  opt.duration = o.duration;
  opt.step = o.step;
  opt.coulomb = !o.without_coulomb;
  opt.timing = !o.no_timing;
  if (!o.voltage.empty()) opt.voltage = control::ParseVoltageSpec(o.voltage, "--voltage");
  for (const std::string& text : o.initial) {
    const std::vector<double> v =
        ParseQuantityList(text, ',', "--initial", kStateUnits, "theta1,theta2,theta1_dot,theta2_dot (rad, rad/s)");
    if (v.size() != 4) {
      throw InputError("--initial", "", fmt::format("'{}': expected theta1,theta2,theta1_dot,theta2_dot (rad, rad/s)", text));
    }
    model::State x;
    x << v[0], v[1], v[2], v[3];
    opt.initial.push_back(x);
  }
  if (!o.com_offsets.empty()) {
    const std::vector<double> v = ParseQuantityList(o.com_offsets, ',', "--com-offsets", {Unit::kMeter}, "O1,O2 in m");
    if (v.size() != 2) throw InputError("--com-offsets", "", fmt::format("'{}': expected O1,O2 in m", o.com_offsets));
    opt.com_offset1 = v[0];
    opt.com_offset2 = v[1];
  }
  return opt;
}

// The report as JSON on stdout.
void PrintJson(const model::RobotModel& m, const CrosscheckCliOptions& o, const interop::CrosscheckOptions& opt,
               const interop::CrosscheckResult& r, bool met) {
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& run : r.runs) {
    runs.push_back({{"initial", {run.initial[0], run.initial[1], run.initial[2], run.initial[3]}},
                    {"ok", run.ok},
                    {"message", run.message},
                    {"brachio_status", run.brachio_status},
                    {"max_angle_difference", Finite(run.max_angle_difference)},
                    {"max_theta1_difference", Finite(run.max_theta1_difference)},
                    {"max_theta2_difference", Finite(run.max_theta2_difference)},
                    {"time_of_max", Finite(run.time_of_max)},
                    {"energy_residual_brachio", Finite(run.energy_residual_brachio)},
                    {"energy_residual_mujoco", Finite(run.energy_residual_mujoco)},
                    {"energy_change", Finite(run.energy_scale)},
                    {"max_abs_theta2", Finite(run.max_abs_theta2)}});
  }
  nlohmann::json out = {{"model", m.name},
                        {"source", m.source},
                        {"ok", r.ok},
                        {"message", r.message},
                        {"mujoco_version", r.mujoco_version},
                        {"integrator", "RK4"},
                        {"step", r.step},
                        {"duration", o.duration},
                        {"coulomb", r.coulomb},
                        {"com_offsets", {opt.com_offset1, opt.com_offset2}},
                        {"voltage", r.voltage},
                        {"brachio_reference", "adams, rtol 1e-12"},
                        {"max_angle_difference", Finite(r.max_angle_difference)},
                        {"runs", runs}};
  if (o.goal) {
    out["goal"] = *o.goal;
    out["goal_met"] = met;
  }
  if (r.timed) {
    nlohmann::json ladder = nlohmann::json::array();
    for (const auto& row : r.timing.ladder) {
      ladder.push_back({{"step", row[0]}, {"error", row[1] < 0 ? nlohmann::json(nullptr) : nlohmann::json(row[1])},
                        {"seconds", row[2]}});
    }
    out["timing"] = {{"brachio_rtol", r.timing.brachio_rtol},
                     {"brachio_method", sim::OdeMethodName(r.timing.brachio_method)},   {"brachio_error", r.timing.brachio_error},
                     {"brachio_seconds", r.timing.brachio_seconds}, {"mujoco_step", r.timing.mujoco_step},
                     {"mujoco_error", r.timing.mujoco_error},   {"mujoco_seconds", r.timing.mujoco_seconds},
                     {"mujoco_converges", r.timing.converges}, {"mujoco_ladder", ladder}};
  }
  std::cout << out.dump(2) << "\n";
}

// The report as text on stdout: one line per run, the largest difference, the timing.
void PrintText(const model::RobotModel& m, const CrosscheckCliOptions& o, const interop::CrosscheckResult& r,
               bool met) {
  std::cout << fmt::format("crosscheck {} against MuJoCo {} (RK4, step {} s), {} s, {}{}\n", m.name, r.mujoco_version,
                           FormatNumber(r.step), FormatNumber(o.duration), r.voltage,
                           r.coulomb ? "" : ", without Coulomb friction");
  for (const auto& run : r.runs) {
    if (!run.ok) {
      std::cout << fmt::format("  from ({:.4g}, {:.4g}, {:.4g}, {:.4g}): failed: {}\n", run.initial[0], run.initial[1],
                               run.initial[2], run.initial[3], run.message);
      continue;
    }
    std::cout << fmt::format(
        "  from ({:.4g}, {:.4g}, {:.4g}, {:.4g}): max angle difference {:.3g} rad (theta1 {:.3g}, theta2 {:.3g}) at "
        "t = {:.2f} s; energy balance residual brachio {:.2g} J, MuJoCo {} (energy change up to {:.3g} J)\n",
        run.initial[0], run.initial[1], run.initial[2], run.initial[3], run.max_angle_difference,
        run.max_theta1_difference, run.max_theta2_difference, run.time_of_max, run.energy_residual_brachio,
        std::isfinite(run.energy_residual_mujoco) ? fmt::format("{:.2g} J", run.energy_residual_mujoco) : "n/a",
        run.energy_scale);
  }
  std::cout << fmt::format("max_angle_difference {:.3g} rad{}\n", r.max_angle_difference,
                           o.goal ? fmt::format(" (goal {:.3g} rad: {})", *o.goal, met ? "met" : "NOT met") : "");
  if (r.timed) {
    const auto& t = r.timing;
    std::cout << fmt::format("timing (first run): brachio {} rtol {:.0e} {:.3g} ms (error {:.2g} rad); ",
                             sim::OdeMethodName(t.brachio_method), t.brachio_rtol, 1e3 * t.brachio_seconds,
                             t.brachio_error);
    if (t.mujoco_step > 0.0) {
      std::cout << fmt::format("MuJoCo step {} s {:.3g} ms (error {:.2g} rad)\n", FormatNumber(t.mujoco_step),
                               1e3 * t.mujoco_seconds, t.mujoco_error);
    } else {
      std::cout << fmt::format("MuJoCo reached brachio's accuracy at no step{}\n",
                               t.converges ? " down to 1e-5 s"
                                           : fmt::format(" (at {} s still {:.2g} rad: the models differ, not the steps)",
                                                         FormatNumber(t.ladder.back()[0]), t.ladder.back()[1]));
    }
  }
  if (!r.ok) std::cout << "failed: " << r.message << "\n";
}

int Run(const CrosscheckCliOptions& o) {
  const model::RobotModel m = LoadModelFor("MODEL", o.model);
  const interop::CrosscheckOptions opt = EngineOptions(o);
  if (o.goal && (!(*o.goal > 0.0) || !std::isfinite(*o.goal))) {
    throw InputError("--goal", "", fmt::format("must be > 0 rad, got {}", FormatNumber(*o.goal)));
  }
  const interop::CrosscheckResult r = interop::Crosscheck(m, opt);
  const bool met = !o.goal || r.max_angle_difference <= *o.goal;
  if (o.json) {
    PrintJson(m, o, opt, r, met);
  } else {
    PrintText(m, o, r, met);
  }
  if (!r.ok) return kExitTaskFailed;
  return met ? kExitCompleted : kExitTaskFailed;
}

}  // namespace

Runner AddCrosscheckCommand(CLI::App& app) {
  auto o = std::make_shared<CrosscheckCliOptions>();
  CLI::App* cmd = app.add_subcommand("crosscheck", "Run the same passive and open-loop runs in MuJoCo and in brachio");
  cmd->add_option("MODEL", o->model, "preset name or YAML path")->required();
  cmd->add_option("--voltage", o->voltage, "open-loop input: zero | step:V | sin:V,HZ | FILE.csv (default zero)");
  cmd->add_option("--initial", o->initial, "theta1,theta2,theta1_dot,theta2_dot (rad, rad/s); repeat for several")
      ->allow_extra_args(false);
  AddQuantityOption(cmd, "--duration", o->duration, Unit::kSecond, "time per run, s");
  AddQuantityOption(cmd, "--step", o->step, Unit::kSecond, "MuJoCo's RK4 step, s (divides 0.01 s)");
  cmd->add_flag("--without-coulomb", o->without_coulomb, "leave Coulomb friction out of both engines");
  cmd->add_flag("--no-timing", o->no_timing, "skip timing the engines");
  AddQuantityOption(cmd, "--goal", o->goal, Unit::kRadian, "exit 1 when the largest angle difference exceeds this, rad");
  cmd->add_option("--com-offsets", o->com_offsets,
                  "O1,O2: MuJoCo's centres of mass this far off the link axes, m (what an import reports)");
  cmd->add_flag("--json", o->json, "print JSON");
  return [o] { return Run(*o); };
}

}  // namespace brachio::cli
