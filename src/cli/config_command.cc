// `brachio config check FILE`: validate a controller config and say what it would run.
#include <cmath>
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "brachio/config/controller_config.h"
#include "commands.h"

namespace brachio::cli {
namespace {
struct ConfigCheckOptions {
  std::string file;
  bool json = false;
};

int Check(const ConfigCheckOptions& o) {
  const config::ControllerConfig c = config::LoadConfig(o.file);
  if (o.json) {
    nlohmann::json rungs = nlohmann::json::array();
    for (std::size_t i = 0; i < c.rungs.size(); ++i) {
      const world::Swing s = world::RungSwing(c.ladder, i);
      const world::Point to = s.TargetOffset();
      nlohmann::json rung = {{"omega", c.rungs[i].omega}, {"arm", NameOf(c.rungs[i].arm)},
                             {"spacing", std::hypot(to.x, to.y)}};  // the distance to its bar
      if (!c.ladder.regular()) {
        rung["target"] = {{"x", s.target.x}, {"y", s.target.y}};
        rung["center"] = world::SwingCenter(s);
      }
      rungs.push_back(rung);
    }
    nlohmann::json j = {{"valid", true}, {"file", o.file}, {"schema_version", c.schema_version},
                        {"law", c.LawKind()}, {"ladder", world::Describe(c.ladder)}, {"rungs", rungs}, {"model", c.model.name},
                        {"control_rate", c.control_rate}, {"gripper_open_lead", c.gripper_open_lead},
                        {"capture_tolerance", c.capture_tolerance}, {"capture_max_speed", c.capture_max_speed}, {"tool", c.provenance.tool},
                        {"git_revision", c.provenance.git_revision}, {"created", c.provenance.created}};
    if (c.swingup) j[c.LawKind()] = config::LawFieldsJson(*c.swingup);
    if (!c.provenance.problem.empty()) j["problem"] = {{"file", c.provenance.problem}, {"sha256", c.provenance.problem_sha256}};
    j["config"] = config::ConfigToJson(c);  // every field, as the file's description has it
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << fmt::format("{}: valid controller config (schema {} v{})\n", o.file, config::kSchemaName,
                             c.schema_version);
    std::cout << config::Describe(c) << "\n";
  }
  return 0;
}
}  // namespace

Runner AddConfigCommand(CLI::App& app) {
  auto o = std::make_shared<ConfigCheckOptions>();
  CLI::App* cfg = app.add_subcommand("config", "Controller configs");
  cfg->require_subcommand(1);
  CLI::App* check = cfg->add_subcommand("check", "Validate a controller config and print what it would run");
  check->add_option("FILE", o->file, "controller config (YAML)")->required();
  check->add_flag("--json", o->json, "print JSON");
  return [o] { return Check(*o); };
}

}  // namespace brachio::cli
