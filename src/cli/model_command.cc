// `brachio model show MODEL [--json]`: parameters with units and the derived quantities.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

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

nlohmann::json Derived(const model::RobotModel& m) {
  const model::DerivedQuantities d = model::Derive(m.parameters);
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

int Show(const ModelShowOptions& o) {
  const model::RobotModel m = LoadModelFor("MODEL", o.model);
  const nlohmann::json derived = Derived(m);
  if (o.json) {
    nlohmann::json params = nlohmann::json::object();
    for (const auto& f : model::ParameterFields()) params[f.name] = m.parameters.*f.member;
    nlohmann::json limits = nlohmann::json::object();
    for (const auto& f : model::LimitFields()) limits[f.name] = m.limits.*f.member;
    nlohmann::json units = nlohmann::json::object();
    for (const auto& f : model::ParameterFields()) units[f.name] = std::string(UnitName(f.unit));
    for (const auto& f : model::LimitFields()) units[std::string("limits.") + f.name] = std::string(UnitName(f.unit));
    const nlohmann::json out = {{"model", m.name}, {"source", m.source}, {"description", m.description},
                                {"parameters", params}, {"limits", limits}, {"units", units},
                                {"derived", derived}};
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("model {} ({})\n", m.name, m.source);
  if (!m.description.empty()) std::cout << "  " << m.description << "\n";
  std::cout << "parameters:\n";
  for (const auto& f : model::ParameterFields()) {
    std::cout << fmt::format("  {:<4} {:>10.6g} {:<10} {}\n", f.name, m.parameters.*f.member, UnitName(f.unit), f.meaning);
  }
  std::cout << "limits:\n";
  for (const auto& f : model::LimitFields()) {
    std::cout << fmt::format("  {:<12} {:>10.6g} {:<6} {}\n", f.name, m.limits.*f.member, UnitName(f.unit), f.meaning);
  }
  std::cout << "derived:\n";
  std::cout << fmt::format("  total mass            {:.6g} kg (m1/m2 = {:.4g})\n", derived["total_mass"].get<double>(),
                           derived["mass_ratio"].get<double>());
  std::cout << fmt::format("  reach l1 + l2         {:.6g} m\n", derived["reach"].get<double>());
  std::cout << fmt::format("  det M over theta2     [{:.6g}, {:.6g}] kg^2*m^4 (positive: M is SPD)\n",
                           derived["det_M_min"].get<double>(), derived["det_M_max"].get<double>());
  std::cout << fmt::format("  m11/2 - m12           {:.6g} kg*m^2, constant in theta2 (eq. 6 needs != 0)\n",
                           derived["controllability_m11_half_minus_m12"].get<double>());
  std::cout << fmt::format("  n12 + n22/2 hanging   {:.6g} 1/(kg*m^2)\n", derived["controllability_gain_hanging"].get<double>());
  std::cout << fmt::format("  straight-arm pendulum {:.6g} rad/s\n", derived["pendulum_frequency_straight"].get<double>());
  return 0;
}

}  // namespace

Runner AddModelCommand(CLI::App& app) {
  auto options = std::make_shared<ModelShowOptions>();
  CLI::App* model = app.add_subcommand("model", "Inspect robot models (presets or YAML files)");
  model->require_subcommand(1);
  CLI::App* show = model->add_subcommand("show", "Print a model's parameters and derived quantities");
  show->add_option("MODEL", options->model, "preset name (table1, ladder-tuned, swingup-tuned, point-mass) or YAML path")
      ->required();
  show->add_flag("--json", options->json, "print JSON");
  return [options] { return Show(*options); };
}

}  // namespace brachio::cli
