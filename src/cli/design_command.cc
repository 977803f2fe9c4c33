// `brachio design ladder`: shooting for ω, one spacing, an irregular ladder, or the ω(d) family.
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <iostream>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/ladder_report.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct DesignLadderOptions {
  std::string spacing;
  std::string model = "table1";
  std::string controller_model;
  std::string condition = "symmetric";
  bool all_roots = false;
  bool json = false;
  std::string output;
  std::string table;
  std::string plot;
  double tolerance = 0.02;
  double rtol = 1e-9;
  std::string command_line;
};

// The spacings a --spacing value asks for, and whether it is a family (A:B:N).
std::vector<double> ParseSpacings(const std::string& text, bool& family) {
  family = text.find(':') != std::string::npos;
  if (family) return ParseGrid(text, "--spacing", 10000);
  return ParseNumberList(text, ',', "--spacing",
                         "D, D1,D2,... (an irregular ladder) or A:B:N (N spacings from A to B), in m");
}

int Run(const DesignLadderOptions& o) {
  bool family = false;
  const std::vector<double> spacings = ParseSpacings(o.spacing, family);
  const model::RobotModel plant = LoadModelFor("--model", o.model);
  const model::RobotModel controller =
      o.controller_model.empty() ? plant : LoadModelFor("--controller-model", o.controller_model);
  design::LadderProblem problem;
  problem.plant = plant.parameters;
  problem.controller = controller.parameters;
  problem.limits = plant.limits;
  problem.condition = design::ParseLadderCondition(o.condition, "--condition");
  const double reach = plant.parameters.l1 + plant.parameters.l2;
  for (const double d : spacings) {
    if (!(d > 0.0 && d < reach)) {
      throw InputError("--spacing", "", fmt::format("{} m is unreachable: expected 0 < d < l1 + l2 = {} m", FormatNumber(d), FormatNumber(reach)));
    }
  }
  if (!(o.tolerance > 0.0 && o.tolerance <= 0.2)) {
    throw InputError("--tolerance", "", fmt::format("{} m: expected a capture tolerance in (0, 0.2] m", FormatNumber(o.tolerance)));
  }
  if (!(o.rtol > 0.0 && o.rtol < 1e-3)) throw InputError("--rtol", "", fmt::format("{}: expected 0 < rtol < 1e-3", FormatNumber(o.rtol)));
  if (family && !o.output.empty()) {
    throw InputError("--output", "", "a config is for one ladder: give --spacing D or D1,D2,...; use --table for a family");
  }
  if (!family && (!o.table.empty() || !o.plot.empty())) {
    throw InputError(o.table.empty() ? "--plot" : "--table", "", "only with a family --spacing A:B:N");
  }
  RequireOutputDirectory(o.output, "--output");
  RequireOutputDirectory(o.table, "--table");
  RequireOutputDirectory(o.plot, "--plot");
  if (!o.plot.empty()) {
    io::TerminalFor(o.plot, "--plot");
    if (!io::GnuplotAvailable()) throw InputError("--plot", "", "gnuplot is not installed (Debian package gnuplot-nox)");
  }
  design::LadderOptions options;
  options.all_roots = o.all_roots;
  options.rtol = options.atol = o.rtol;

  // A family is a sweep over regular ladders; a list is an irregular ladder, whose rung i
  // starts from the bar D(i−1) behind (the first from D(0)) and, where the two differ, is
  // designed for reach instead of the symmetric orbit, which then does not exist.
  std::vector<design::LadderDesign> designs;
  std::vector<std::string> conditions;
  if (family) {
    designs = design::DesignLadderFamily(problem, spacings, options);
    conditions.assign(designs.size(), o.condition);
  } else {
    for (std::size_t i = 0; i < spacings.size(); ++i) {
      design::LadderProblem rung = problem;
      rung.spacing = spacings[i];
      rung.rear_spacing = spacings[i == 0 ? 0 : i - 1];
      if (rung.rear_spacing != rung.spacing && rung.condition == design::LadderCondition::kSymmetric) {
        rung.condition = design::LadderCondition::kReach;
      }
      conditions.push_back(design::LadderConditionName(rung.condition));
      designs.push_back(design::DesignLadder(rung, options));
      if (designs.back().report.converged()) options.omega_guess = designs.back().omega;
    }
  }
  bool all_converged = true;
  for (const auto& d : designs) all_converged = all_converged && d.report.converged();

  if (family) {
    io::Table table;
    table.columns = design::FamilyColumns();
    double total = 0.0;
    for (std::size_t i = 0; i < designs.size(); ++i) {
      table.rows.push_back(design::FamilyRow(designs[i], spacings[i]));
      total += designs[i].report.solve_seconds;
    }
    if (!o.plot.empty()) {
      design::PlotFamily({{plant.name, table}}, o.plot,
                         fmt::format("ladder omega against bar spacing ({} condition, {})", o.condition, plant.name));
    }
    if (!o.table.empty()) io::WriteCsv(o.table, table);  // after the figure, which can fail
    if (o.json) {
      nlohmann::json rows = nlohmann::json::array();
      for (std::size_t i = 0; i < designs.size(); ++i) {
        problem.spacing = spacings[i];
        rows.push_back(design::LadderDesignJson(designs[i], problem, plant.name));
      }
      std::cout << nlohmann::json({{"model", plant.name}, {"condition", o.condition}, {"spacings", spacings.size()},
                                   {"converged", all_converged}, {"solve_seconds", total}, {"designs", rows}})
                       .dump(2)
                << "\n";
    } else {
      if (o.table.empty()) std::cout << io::ToCsv(table);
      std::cout << fmt::format("brachio design ladder: {} spacings from {} to {} m on {} ({} condition): {} converged, "
                               "{:.1f} ms in all\n",
                               spacings.size(), spacings.front(), spacings.back(), plant.name, o.condition,
                               all_converged ? "all" : "not all", 1e3 * total);
      if (!o.table.empty()) std::cout << fmt::format("  wrote {}\n", o.table);
      if (!o.plot.empty()) std::cout << fmt::format("  wrote {}\n", o.plot);
    }
    return all_converged ? 0 : 1;
  }

  if (o.json) {
    if (designs.size() == 1) {
      problem.spacing = spacings[0];
      nlohmann::json j = design::LadderDesignJson(designs[0], problem, plant.name);
      if (!o.output.empty() && all_converged) j["config"] = o.output;
      std::cout << j.dump(2) << "\n";
    } else {
      nlohmann::json rows = nlohmann::json::array();
      for (std::size_t i = 0; i < designs.size(); ++i) {
        problem.spacing = spacings[i];
        rows.push_back(design::LadderDesignJson(designs[i], problem, plant.name));
      }
      std::cout << nlohmann::json({{"model", plant.name}, {"converged", all_converged}, {"rungs", rows}}).dump(2) << "\n";
    }
  } else {
    for (std::size_t i = 0; i < designs.size(); ++i) {
      const design::LadderDesign& d = designs[i];
      std::cout << fmt::format("brachio design ladder: d = {} m{} on {} ({} condition, controller model {})\n",
                               spacings[i], i > 0 && spacings[i - 1] != spacings[i] ? fmt::format(" after {} m", spacings[i - 1]) : "",
                               plant.name, conditions[i], controller.name);
      if (d.report.converged()) {
        std::cout << fmt::format("  omega            {:.6f} rad/s (locomotion time pi/omega = {:.4f} s)\n", d.omega,
                                 d.locomotion_time);
        std::cout << fmt::format("  arrival          miss {:.3g} m, gripper speed {:.3g} m/s at t = {:.4f} s\n",
                                 d.capture_error, d.arrival_speed, d.arrival_time);
        std::cout << fmt::format("  peaks            |v_r| {:.3f} V (limit {} V), |theta2_dot| {:.3f} rad/s (limit {:.3f}){}\n",
                                 d.peak_voltage, plant.limits.voltage, d.peak_elbow_speed, plant.limits.elbow_speed,
                                 d.within_limits ? "" : "  EXCEEDS THE LIMITS");
      } else {
        std::cout << fmt::format("  no design: {}\n", d.report.message);
      }
      std::cout << fmt::format("  solver           {}, {} iterations, {} simulations, residual {:.2g}, {:.2f} ms\n",
                               design::SolverStatusName(d.report.status), d.report.iterations, d.report.simulations,
                               d.report.residual, 1e3 * d.report.solve_seconds);
      for (const auto& r : d.roots) {
        if (o.all_roots || !r.physical) {
          std::cout << fmt::format("  other root       omega {:.6f} rad/s: {}\n", r.omega,
                                   r.physical ? "physical" : r.rejection);
        }
      }
    }
  }
  if (!all_converged) return 1;
  if (!o.output.empty()) {
    config::ControllerConfig c;
    c.model = controller;
    c.law = config::LawKind::kLadder;
    for (std::size_t i = 0; i < designs.size(); ++i) c.rungs.push_back({spacings[i], designs[i].omega});
    c.capture_tolerance = o.tolerance;
    c.provenance = config::MakeProvenance(o.command_line);
    c.provenance.solver_status = design::SolverStatusName(designs.back().report.status);
    for (const auto& d : designs) c.provenance.residual = std::max(c.provenance.residual, std::abs(d.report.residual));
    c.provenance.condition = conditions.front();
    for (std::size_t i = 1; i < conditions.size(); ++i) {
      if (conditions[i] != conditions.front()) c.provenance.condition += "," + conditions[i];
    }
    config::SaveConfig(o.output, c);
    if (!o.json) std::cout << fmt::format("  wrote            {}\n", o.output);
  }
  return 0;
}

}  // namespace

Runner AddDesignCommand(CLI::App& app, const std::string& command_line) {
  auto o = std::make_shared<DesignLadderOptions>();
  o->command_line = command_line;
  CLI::App* design = app.add_subcommand("design", "Design controllers by shooting and search");
  design->require_subcommand(1);
  CLI::App* ladder = design->add_subcommand("ladder", "Find the ladder frequency omega for a bar spacing");
  ladder->add_option("--spacing", o->spacing, "D, D1,D2,... (irregular ladder) or A:B:N (family), m")->required();
  ladder->add_option("--model", o->model, "plant model: preset name or YAML path")->capture_default_str();
  ladder->add_option("--controller-model", o->controller_model, "model the law cancels (default: the plant's)");
  ladder->add_option("--condition", o->condition, "symmetric | reach | capture")->capture_default_str();
  ladder->add_flag("--all-roots", o->all_roots, "scan the whole range and report every root");
  ladder->add_option("-o,--output", o->output, "write the controller config (YAML) here");
  ladder->add_option("--table", o->table, "family: write the omega(d) table (CSV) here");
  ladder->add_option("--plot", o->plot, "family: write the omega(d) figure (.svg or .png) here");
  ladder->add_option("--tolerance", o->tolerance, "capture tolerance recorded in the config, m")->capture_default_str();
  ladder->add_option("--rtol", o->rtol, "CVODES tolerance of the refinement")->capture_default_str();
  ladder->add_flag("--json", o->json, "print JSON");
  const Runner swingup = AddSwingUpDesignCommand(*design, command_line);
  return [o, ladder, swingup] { return ladder->parsed() ? Run(*o) : swingup(); };
}

}  // namespace brachio::cli
