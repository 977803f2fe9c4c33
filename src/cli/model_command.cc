// `brachio model show MODEL [--json]`: parameters with units and the derived quantities.
// `brachio model import ROBOT.urdf ...`: a URDF's planar two-link chain as a model file.
// `brachio model export MODEL --mjcf out.xml | --urdf out.urdf`: the model for other tools.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <optional>
#include <iostream>
#include <nlohmann/json.hpp>

#include "brachio/config/controller_config.h"
#include "brachio/interop/export.h"
#include "brachio/interop/urdf_import.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/read_file.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct ModelShowOptions {
  std::string model;
  bool json = false;
};

nlohmann::json Derived(const model::Parameters& p) {
  const model::DerivedQuantities d = model::Derive(p);
  return {
      {"total_mass", d.total_mass},
      {"mass_ratio", d.mass_ratio},
      {"reach", d.reach},
      {"m22", d.m22},
      {"m11_hanging", d.m11_hanging},
      {"m12_hanging", d.m12_hanging},
      {"det_M_min", d.det_min},
      {"det_M_max", d.det_max},
      {"controllability_m11_half_minus_m12", d.controllability_numerator},
      {"controllability_gain_hanging", d.controllability_gain_hanging},
      {"pendulum_frequency_straight", d.pendulum_frequency_straight},
  };
}

nlohmann::json ParametersJson(const model::Parameters& p) {
  nlohmann::json params = nlohmann::json::object();
  for (const auto& f : model::ParameterFields()) params[f.name] = p.*f.member;
  return params;
}

std::string LawsVerdict(const model::Parameters& p) {
  const std::string problem = model::TargetDynamicsProblem(p);
  return problem.empty() ? "usable" : problem;
}

void PrintDerived(const nlohmann::json& derived, const std::string& indent) {
  std::cout << fmt::format("{}total mass            {:.6g} kg (m1/m2 = {:.4g})\n", indent, derived["total_mass"].get<double>(),
                           derived["mass_ratio"].get<double>());
  std::cout << fmt::format("{}reach l1 + l2         {:.6g} m\n", indent, derived["reach"].get<double>());
  std::cout << fmt::format("{}det M over theta2     [{:.6g}, {:.6g}] kg^2*m^4 (positive: M is SPD)\n", indent,
                           derived["det_M_min"].get<double>(), derived["det_M_max"].get<double>());
  std::cout << fmt::format("{}m11/2 - m12           {:.6g} kg*m^2, constant in theta2 (eq. 6 needs != 0)\n", indent,
                           derived["controllability_m11_half_minus_m12"].get<double>());
  std::cout << fmt::format("{}n12 + n22/2 hanging   {:.6g} 1/(kg*m^2)\n", indent,
                           derived["controllability_gain_hanging"].get<double>());
  std::cout << fmt::format("{}straight-arm pendulum {:.6g} rad/s\n", indent, derived["pendulum_frequency_straight"].get<double>());
}

int Show(const ModelShowOptions& o) {
  const model::RobotModel m = LoadModelFor("MODEL", o.model);
  const nlohmann::json derived = Derived(m.parameters);
  if (o.json) {
    nlohmann::json limits = nlohmann::json::object();
    for (const auto& f : model::LimitFields()) limits[f.name] = m.limits.*f.member;
    nlohmann::json units = nlohmann::json::object();
    for (const auto& f : model::ParameterFields()) units[f.name] = std::string(UnitName(f.unit));
    for (const auto& f : model::LimitFields()) units[std::string("limits.") + f.name] = std::string(UnitName(f.unit));
    nlohmann::json provenance = nlohmann::json::object();
    for (const auto& [key, text] : m.provenance) provenance[key] = text;
    nlohmann::json out = {{"model", m.name}, {"source", m.source}, {"description", m.description},
                          {"provenance", provenance},
                          {"parameters", ParametersJson(m.parameters)}, {"limits", limits}, {"units", units},
                          {"derived", derived},
                          {"target_dynamics_laws", LawsVerdict(m.parameters)}};
    // The other arm on the pivot: its own parameters, or (null) the same ones.
    out["pivot_b"] = nullptr;
    if (m.pivot_b) {
      out["pivot_b"] = {{"parameters", ParametersJson(*m.pivot_b)}, {"derived", Derived(*m.pivot_b)},
                        {"target_dynamics_laws", LawsVerdict(*m.pivot_b)}};
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("model {} ({})\n", m.name, m.source);
  if (!m.description.empty()) std::cout << "  " << m.description << "\n";
  if (!m.provenance.empty()) {
    std::cout << "provenance:\n";
    for (const auto& [key, text] : m.provenance) std::cout << fmt::format("  {}: {}\n", key, text);
  }
  // The optional terms only when one of the pivots has them; arm B's column only when it differs.
  const auto any_on = [&](const model::ParameterField& f) {
    return m.parameters.*f.member != 0.0 || (m.pivot_b && *m.pivot_b.*f.member != 0.0);
  };
  std::vector<std::string> off;
  std::cout << (m.pivot_b ? "parameters:   arm A holds   arm B holds\n" : "parameters:\n");
  for (const auto& f : model::ParameterFields()) {
    if (f.optional && !any_on(f)) {
      off.emplace_back(f.name);
      continue;
    }
    const std::string b = m.pivot_b ? fmt::format(" {:>12.6g}", *m.pivot_b.*f.member) : "";
    std::cout << fmt::format("  {:<4} {:>10.6g}{} {:<10} {}\n", f.name, m.parameters.*f.member, b, UnitName(f.unit), f.meaning);
  }
  if (!off.empty()) std::cout << fmt::format("  ({}: off)\n", fmt::join(off, ", "));
  if (!m.pivot_b) std::cout << "  (with arm B on the pivot: the same parameters, as for a robot symmetric about its elbow)\n";
  std::cout << "limits:\n";
  for (const auto& f : model::LimitFields()) {
    if (f.optional && m.limits.*f.member == 0.0) continue;
    std::cout << fmt::format("  {:<12} {:>10.6g} {:<6} {}\n", f.name, m.limits.*f.member, UnitName(f.unit), f.meaning);
  }
  std::cout << (m.pivot_b ? "derived (arm A holds):\n" : "derived:\n");
  PrintDerived(derived, "  ");
  if (m.pivot_b) {
    std::cout << "derived (arm B holds):\n";
    PrintDerived(Derived(*m.pivot_b), "  ");
  }
  for (const auto& [arm, p] : {std::pair{"", &m.parameters}, std::pair{" with arm B on the pivot", m.pivot_b ? &*m.pivot_b : nullptr}}) {
    if (!p) continue;
    if (const std::string problem = model::TargetDynamicsProblem(*p); !problem.empty()) {
      std::cout << fmt::format("the target-dynamics laws (ladder, swing-up) cannot use this model{}: {}\n", arm, problem);
    }
  }
  return 0;
}

struct ModelImportOptions {
  std::string urdf;
  std::string pivot_link;
  std::string elbow_joint;
  std::string tip_frame;
  std::string tip;
  std::string plane = "auto";
  std::string damping;
  std::string friction;
  std::optional<double> torque_constant;
  std::string base;
  std::string name;
  std::string notice;
  std::string output;
  bool model_com_offsets = false;
  bool json = false;
  bool both_arms = false;
  std::string command_line;
};

// A licence or notice file as YAML comment lines, so that it travels with the model file.
std::string NoticeComments(const std::string& path, const std::string& urdf) {
  const std::string text = io::ReadRegularFile(path, "notice");
  std::string out = fmt::format("# This model is derived from {}, published under the licence below ({}).\n#\n",
                                urdf, path);
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (const char c : line) {
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t') {
        throw InputError(path, "", "a notice must be plain text lines (found a control byte)");
      }
      if (static_cast<unsigned char>(c) >= 0x80) {
        throw InputError(path, "", "a notice must be ASCII text (found a byte >= 0x80)");
      }
    }
    out += line.empty() ? "#\n" : "# " + line + "\n";
    begin = end + 1;
  }
  return out;
}

nlohmann::json LinkJson(const interop::ReducedLink& l) {
  return {{"links", l.links}, {"mass", l.mass}, {"length", l.length}, {"lc", l.lc}, {"com_offset", l.com_offset},
          {"com_normal", l.com_normal}, {"inertia", l.inertia}};
}

int Import(const ModelImportOptions& o) {
  interop::UrdfImportOptions opt;
  opt.pivot_link = o.pivot_link;
  opt.elbow_joint = o.elbow_joint;
  if (!o.tip_frame.empty()) opt.tip_frame = o.tip_frame;
  if (!o.tip.empty()) {
    const std::vector<double> v = ParseQuantityList(o.tip, ',', "--tip", {Unit::kMeter}, "X,Y,Z in m (the gripper in the elbow's child link)");
    if (v.size() != 3) throw InputError("--tip", "", fmt::format("'{}': expected X,Y,Z in m", o.tip));
    opt.tip_point = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  opt.plane = interop::ParsePlane(o.plane, "--plane");
  const auto pair = [](const std::string& text, const char* flag, Unit unit, const char* what, std::optional<double>& a,
                       std::optional<double>& b) {
    if (text.empty()) return;
    const std::vector<double> v = ParseQuantityList(text, ',', flag, {unit}, what);
    if (v.size() != 2) throw InputError(flag, "", fmt::format("'{}': expected {}", text, what));
    for (double x : v) {
      if (!(x >= 0.0) || x > model::kMaxFriction) {
        throw InputError(flag, "", fmt::format("'{}': expected {} (each >= 0 and <= {})", text, what,
                                               FormatNumber(model::kMaxFriction)));
      }
    }
    a = v[0];
    b = v[1];
  };
  pair(o.damping, "--damping", Unit::kNewtonMeterSecond, "D1,D2 in N*m*s/rad (pivot, elbow)", opt.d1, opt.d2);
  pair(o.friction, "--friction", Unit::kNewtonMeter, "C1,C2 in N*m (pivot, elbow)", opt.c1, opt.c2);
  if (o.torque_constant) {
    if (!(*o.torque_constant > 0.0) || *o.torque_constant > model::kMaxTorqueConstant) {
      throw InputError("--torque-constant", "", fmt::format("must be > 0 and <= {} N*m/V, got {}",
                                                            FormatNumber(model::kMaxTorqueConstant),
                                                            FormatNumber(*o.torque_constant)));
    }
    opt.K = o.torque_constant;
  }
  if (!o.base.empty()) opt.base = LoadModelFor("--base", o.base);
  opt.name = o.name;
  opt.model_com_offsets = o.model_com_offsets;
  opt.both_arms = o.both_arms;
  opt.command_line = o.command_line;
  RequireOutputDirectory(o.output, "-o");
  const std::string notice = o.notice.empty() ? std::string() : NoticeComments(o.notice, o.urdf);
  const interop::UrdfImport r = interop::ImportUrdf(o.urdf, opt);
  io::WriteFileAtomically(o.output, notice + model::ModelToYaml(r.model));
  const model::Parameters& p = r.model.parameters;
  if (o.json) {
    nlohmann::json params = nlohmann::json::object();
    for (const auto& f : model::ParameterFields()) params[f.name] = p.*f.member;
    nlohmann::json limits = nlohmann::json::object();
    for (const auto& f : model::LimitFields()) limits[f.name] = r.model.limits.*f.member;
    nlohmann::json sources = nlohmann::json::object();
    for (const auto& [field, where] : r.sources) sources[field] = where;
    nlohmann::json out = {
        {"model", r.model.name}, {"output", o.output}, {"urdf", r.urdf_path}, {"urdf_sha256", r.urdf_sha256},
        {"robot", r.robot_name}, {"pivot_joint", r.pivot_joint}, {"elbow_joint", o.elbow_joint}, {"tip", r.tip},
        {"plane", r.plane}, {"normal", {r.normal.x(), r.normal.y(), r.normal.z()}},
        {"theta1_offset", r.theta1_offset}, {"theta2_offset", r.theta2_offset}, {"theta2_sign", r.theta2_sign},
        {"link1", LinkJson(r.link1)}, {"link2", LinkJson(r.link2)},
        {"offset_gravity_torque", r.offset_gravity_torque}, {"offset_gravity_fraction", r.offset_gravity_fraction},
        {"offset_coupling_fraction", r.offset_coupling_fraction},
        {"parameters", params}, {"limits", limits}, {"sources", sources}, {"ignored_links", r.ignored}};
    if (r.model.pivot_b) {
      nlohmann::json pivot_b = nlohmann::json::object();
      for (const auto& f : model::ParameterFields()) pivot_b[f.name] = (*r.model.pivot_b).*f.member;
      out["pivot_b"] = pivot_b;
      out["pivot_b_link1"] = LinkJson(r.pivot_b_link1);
      out["pivot_b_link2"] = LinkJson(r.pivot_b_link2);
      out["pivot_b_flipped_difference"] = r.flipped_difference;
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("imported {} from {} (sha256 {}) into {}\n", r.robot_name, r.urdf_path, r.urdf_sha256, o.output);
  std::cout << fmt::format("  plane {}; pivot joint {}, elbow joint {}, tip {}\n", r.plane, r.pivot_joint,
                           o.elbow_joint, r.tip);
  std::cout << fmt::format("  theta1 = q1 {:+.6f} rad, theta2 = {}q2 {:+.6f} rad\n", r.theta1_offset,
                           r.theta2_sign < 0 ? "-" : "", r.theta2_offset);
  for (const auto* l : {&r.link1, &r.link2}) {
    std::cout << fmt::format("  link {}: {} kg, length {:.6f} m, lc {:.6f} m, inertia {:.6g} kg*m^2 ({})\n",
                             l == &r.link1 ? 1 : 2, l->mass, l->length, l->lc, l->inertia, fmt::join(l->links, " + "));
    std::cout << fmt::format("          centre of mass {:+.6f} m off the link axis ({})\n", l->com_offset,
                             o.model_com_offsets ? "modelled: e1, e2" : "not modelled: --model-com-offsets models it");
  }
  if (!o.model_com_offsets) {
    std::cout << fmt::format("  the offsets leave out up to {:.4f} N*m of gravity torque ({:.2f} % of the largest) and "
                             "change the coupling m2*l1*lc2 by up to {:.2f} %\n",
                             r.offset_gravity_torque, 100.0 * r.offset_gravity_fraction,
                             100.0 * r.offset_coupling_fraction);
  }
  for (const auto& [field, where] : r.sources) std::cout << fmt::format("  {}: {}\n", field, where);
  if (!r.ignored.empty()) std::cout << fmt::format("  not part of the robot: {}\n", fmt::join(r.ignored, ", "));
  if (r.model.pivot_b) {
    for (const auto* l : {&r.pivot_b_link1, &r.pivot_b_link2}) {
      std::cout << fmt::format("  pivot B link {}: {} kg, length {:.6f} m, lc {:.6f} m, inertia {:.6g} kg*m^2, centre of "
                               "mass {:+.6f} m off its axis\n",
                               l == &r.pivot_b_link1 ? 1 : 2, l->mass, l->length, l->lc, l->inertia, l->com_offset);
    }
    std::cout << fmt::format("  pivot B against Flipped(pivot A): {}\n",
                             r.flipped_difference_field.empty()
                                 ? std::string("equal in every field")
                                 : fmt::format("largest relative difference {:.2g} ({})", r.flipped_difference,
                                               r.flipped_difference_field));
  }
  return 0;
}

struct ModelExportOptions {
  std::string model;
  std::string mjcf;
  std::string urdf;
  std::optional<double> spacing;
  std::string config;
  std::optional<double> timestep;
};

// The bars to export: a regular ladder of --spacing, or the ladder of --config's file, each
// within the model's reach; none without either.
std::vector<world::Point> ExportedBars(const ModelExportOptions& o, const model::RobotModel& m) {
  if (o.spacing && !o.config.empty()) throw InputError("--spacing", "", "give --spacing or --config, not both");
  if (o.spacing) {
    model::RequireReachable(m.parameters, *o.spacing, "--spacing", "");
    return interop::ExportBars(world::Ladder::Regular(*o.spacing));
  }
  if (o.config.empty()) return {};
  const config::ControllerConfig c = config::LoadConfig(o.config);
  world::Validate(c.ladder, m.parameters.l1 + m.parameters.l2, o.config, "ladder.");
  return interop::ExportBars(c.ladder);
}

int Export(const ModelExportOptions& o) {
  if (o.mjcf.empty() == o.urdf.empty()) {
    throw InputError("--mjcf", "", "give exactly one of --mjcf FILE.xml or --urdf FILE.urdf");
  }
  const model::RobotModel m = LoadModelFor("MODEL", o.model);
  interop::ExportOptions opt;
  opt.bars = ExportedBars(o, m);
  if (o.timestep) {
    if (!(*o.timestep > 0.0) || *o.timestep > 0.1) {
      throw InputError("--timestep", "", fmt::format("must be > 0 and <= 0.1 s, got {}", FormatNumber(*o.timestep)));
    }
    opt.timestep = *o.timestep;
  }
  const std::string& path = o.mjcf.empty() ? o.urdf : o.mjcf;
  const char* flag = o.mjcf.empty() ? "--urdf" : "--mjcf";
  RequireOutputDirectory(path, flag);
  io::WriteFileAtomically(path, o.mjcf.empty() ? interop::ToUrdf(m, opt) : interop::ToMjcf(m, opt));
  std::cout << fmt::format("wrote {} ({} of model {}{})\n", path, o.mjcf.empty() ? "URDF" : "MJCF", m.name,
                           opt.bars.empty() ? "" : fmt::format(", {} bars", opt.bars.size()));
  return 0;
}

}  // namespace

Runner AddModelCommand(CLI::App& app, const std::string& command_line) {
  auto options = std::make_shared<ModelShowOptions>();
  CLI::App* model = app.add_subcommand("model", "Inspect robot models (presets or YAML files)");
  model->require_subcommand(1);
  CLI::App* show = model->add_subcommand("show", "Print a model's parameters and derived quantities");
  show->add_option("MODEL", options->model, "preset name (table1, ladder-tuned, swingup-tuned, point-mass) or YAML path")
      ->required();
  show->add_flag("--json", options->json, "print JSON");

  auto imp = std::make_shared<ModelImportOptions>();
  imp->command_line = command_line;
  CLI::App* import = model->add_subcommand("import", "Reduce a URDF's planar two-link chain to a model file");
  import->add_option("URDF", imp->urdf, "the robot's URDF file")->required();
  import->add_option("--pivot-link", imp->pivot_link, "the link holding the bar (its parent joint is the pivot)")->required();
  import->add_option("--elbow-joint", imp->elbow_joint, "the actuated elbow joint")->required();
  import->add_option("--tip-frame", imp->tip_frame, "the link whose origin is the free gripper");
  import->add_option("--tip", imp->tip, "X,Y,Z: the free gripper in the elbow's child link frame, m")->type_name(QuantityTypeName(Unit::kMeter));
  import->add_option("--plane", imp->plane, "auto|yz|xz|xy: the plane of motion in the URDF's root frame");
  import->add_option("--damping", imp->damping, "D1,D2: viscous friction, N*m*s/rad (wins over the URDF's)");
  import->add_option("--friction", imp->friction, "C1,C2: Coulomb friction, N*m (wins over the URDF's)");
  AddQuantityOption(import, "--torque-constant", imp->torque_constant, Unit::kNewtonMeterPerVolt, "K, N*m/V (default 1: a torque-controlled motor)");
  import->add_option("--base", imp->base, "a model giving what the URDF and the flags do not");
  import->add_option("--name", imp->name, "the model's name (default: the URDF robot's)");
  import->add_option("--notice", imp->notice, "a licence file copied as comments at the top of the model file");
  import->add_option("-o,--output", imp->output, "the model file to write (YAML)")->required();
  import->add_flag("--model-com-offsets", imp->model_com_offsets,
                   "model each centre of mass off its link axis (e1, e2) instead of reporting it and leaving it out");
  import->add_flag("--both-arms", imp->both_arms,
                   "also import the robot held by its other arm's gripper (the tip) as the model's pivot_b");
  import->add_flag("--json", imp->json, "print the reduction as JSON");

  auto exp = std::make_shared<ModelExportOptions>();
  CLI::App* exporter = model->add_subcommand("export", "Write a model as a MuJoCo MJCF or a URDF file");
  exporter->add_option("MODEL", exp->model, "preset name or YAML path")->required();
  exporter->add_option("--mjcf", exp->mjcf, "the MJCF file to write");
  exporter->add_option("--urdf", exp->urdf, "the URDF file to write");
  AddQuantityOption(exporter, "--spacing", exp->spacing, Unit::kMeter, "bars at +-D m from the pivot bar, as sites (default: the pivot bar only)");
  exporter->add_option("--config", exp->config, "the bars of this config's ladder (its pivot bar, bar 1, at the origin)");
  AddQuantityOption(exporter, "--timestep", exp->timestep, Unit::kSecond, "MJCF: the integrator step, s (default 1e-4, RK4)");
  return [options, imp, exp, model, show, import, exporter] {
    if (import->parsed()) return Import(*imp);
    if (exporter->parsed()) return Export(*exp);
    return Show(*options);
  };
}

}  // namespace brachio::cli
