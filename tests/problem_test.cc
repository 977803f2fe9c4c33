// Design problems as data (design/problem.h): the shipped problem files, reading and writing
// them, every bad input named by file and field, model paths relative to the problem file, and
// the design → config path the CLI, the notebooks and the studies share (SolveLadder,
// SolveSwingUp, DesignLadderRungs, ToControllerConfig).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/design/problem.h"
#include "brachio/model/model_io.h"

namespace {

namespace fs = std::filesystem;
namespace design = brachio::design;
using brachio::InputError;

std::string Problems(const std::string& name) { return std::string(BRACHIO_SOURCE_DIR) + "/problems/" + name; }

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string Replace(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the fixture";
  if (at == std::string::npos) return text;
  return text.substr(0, at) + to + text.substr(at + from.size());
}

// --- the shipped problems -----------------------------------------------------------------------

TEST(ProblemFiles, PaperLadderIsTheTableOneLadderAtSixtyCentimetres) {
  const design::DesignProblem p = design::LoadProblem(Problems("paper-ladder-0.6.yaml"));
  EXPECT_EQ(p.kind, design::ProblemKind::kLadder);
  EXPECT_EQ(p.name, "paper-ladder-0.6");
  EXPECT_EQ(p.plant, "table1");
  EXPECT_TRUE(p.controller.empty());
  ASSERT_EQ(p.spacings.values.size(), 1u);
  EXPECT_EQ(p.spacings.values[0], 0.6);
  EXPECT_EQ(p.condition, design::LadderCondition::kSymmetric);
  EXPECT_EQ(p.capture_tolerance, 0.02);
  EXPECT_EQ(p.rtol, 1e-9);
  EXPECT_EQ(p.sha256.size(), 64u);
}

TEST(ProblemFiles, PaperSwingUpSearchesWithTheRuntimesKickTowardTheBarAhead) {
  const design::DesignProblem p = design::LoadProblem(Problems("paper-swingup-0.6.yaml"));
  EXPECT_EQ(p.kind, design::ProblemKind::kSwingUp);
  EXPECT_EQ(p.plant, "swingup-tuned");
  EXPECT_TRUE(p.search);
  EXPECT_TRUE(p.kick.IsPulse());
  EXPECT_EQ(p.kick.voltage, 3.0);
  EXPECT_EQ(p.kick.duration, 0.1);
  EXPECT_EQ(p.side, design::CaptureSide::kFront);
  EXPECT_EQ(p.box.ke_min, 0.01);
  EXPECT_EQ(p.box.ke_max, 1.5);
  EXPECT_EQ(p.box.ratio_min, 0.9);
  EXPECT_EQ(p.box.ratio_max, 1.3);
  EXPECT_FALSE(p.omega.has_value());  // the ladder design's
  EXPECT_EQ(p.limit_margin, 0.9);
  EXPECT_NO_THROW(design::RequireConfigurable(p));
  // Without the field, a problem keeps its peaks within 0.9 of the limits too (the flags' default).
  std::string text = ReadText(Problems("paper-swingup-0.6.yaml"));
  text.erase(text.find("  limit_margin: 0.9\n"), std::string("  limit_margin: 0.9\n").size());
  EXPECT_EQ(design::ParseProblem(text, "p.yaml").limit_margin, 0.9);
}

// Written and read back, a problem is the same problem (every field, exact doubles).
TEST(ProblemFiles, YamlRoundTrip) {
  std::vector<design::DesignProblem> problems = {design::LoadProblem(Problems("paper-ladder-0.6.yaml")),
                                                 design::LoadProblem(Problems("paper-swingup-0.6.yaml"))};
  design::DesignProblem family = problems[0];
  family.spacings = design::Spacings::Family(0.3, 0.95, 66);
  family.condition = design::LadderCondition::kReach;
  family.controller = "point-mass";
  problems.push_back(family);
  design::DesignProblem irregular = problems[0];
  irregular.spacings.form = design::Spacings::Form::kList;
  irregular.spacings.values = {0.5, 0.1 + 0.2 + 0.3, 0.55};
  irregular.condition = design::LadderCondition::kCapture;
  problems.push_back(irregular);
  design::DesignProblem gains = problems[1];
  gains.search = false;
  gains.ke = 0.47;
  gains.energy_ratio = 1.0 / 3.0 + 1.0;
  gains.omega = 3.3;
  gains.kick = design::Kick{};
  gains.kick.speed = -0.5;
  gains.horizon = 9.5;
  gains.side = design::CaptureSide::kRear;
  gains.limit_margin = 0.9;
  problems.push_back(gains);
  for (const auto& p : problems) {
    const std::string text = design::ProblemToYaml(p);
    design::DesignProblem back;
    ASSERT_NO_THROW(back = design::ParseProblem(text, "round-trip.yaml")) << text;
    EXPECT_EQ(back.kind, p.kind);
    EXPECT_EQ(back.name, p.name);
    EXPECT_EQ(back.plant, p.plant);
    EXPECT_EQ(back.controller, p.controller);
    EXPECT_EQ(back.spacings.form, p.spacings.form) << text;
    EXPECT_EQ(back.spacings.values, p.spacings.values) << text;
    EXPECT_EQ(back.condition, p.condition);
    EXPECT_EQ(back.capture_tolerance, p.capture_tolerance);
    EXPECT_EQ(back.rtol, p.rtol);
    if (p.kind == design::ProblemKind::kSwingUp) {
      EXPECT_EQ(back.search, p.search);
      EXPECT_EQ(back.omega, p.omega);
      EXPECT_EQ(back.kick.speed, p.kick.speed);
      EXPECT_EQ(back.kick.voltage, p.kick.voltage);
      EXPECT_EQ(back.kick.duration, p.kick.duration);
      EXPECT_EQ(back.horizon, p.horizon);
      EXPECT_EQ(back.side, p.side);
      EXPECT_EQ(back.limit_margin, p.limit_margin);
      if (p.search) {
        EXPECT_EQ(back.box.ke_min, p.box.ke_min);
        EXPECT_EQ(back.box.ke_max, p.box.ke_max);
        EXPECT_EQ(back.box.objective, p.box.objective);
        EXPECT_EQ(back.box.seed, p.box.seed);
      } else {
        EXPECT_EQ(back.ke, p.ke);
        EXPECT_EQ(back.energy_ratio, p.energy_ratio);
      }
    }
  }
}

// A family ends on its `to` exactly: 0.3 + (0.95 - 0.3) 56/56 is 0.9499999999999997, which
// ProblemToYaml wrote as the family's end, so the problem read back was another one. Found by
// fuzz_problem's round trip (fuzz/corpus/problem/regress-family-end-rounds.yaml).
TEST(ProblemFiles, FamilyEndsOnItsLastSpacingAndRoundTrips) {
  const design::Spacings s = design::Spacings::Family(0.3, 0.95, 57);
  ASSERT_EQ(s.values.size(), 57u);
  EXPECT_EQ(s.values.front(), 0.3);
  EXPECT_EQ(s.values.back(), 0.95);
  const std::string v = ReadText(Problems("paper-ladder-0.6.yaml"));
  const design::DesignProblem p =
      design::ParseProblem(Replace(v, "spacing: 0.6 m", "spacing: {from: 0.3 m, to: 0.95 m, count: 57}"), "family.yaml");
  const design::DesignProblem back = design::ParseProblem(design::ProblemToYaml(p), "back.yaml");
  EXPECT_EQ(back.spacings.values, p.spacings.values);
  EXPECT_EQ(design::ProblemToYaml(back), design::ProblemToYaml(p));
}

// --- bad input: file and field named -----------------------------------------------------------

struct BadCase {
  const char* what;
  std::string text;
  std::string field;    // InputError::field() must be this
  std::string message;  // and the message contain this (may be empty)
};

void ExpectRejected(const BadCase& c) {
  SCOPED_TRACE(c.what);
  try {
    design::ParseProblem(c.text, "bad.yaml");
    ADD_FAILURE() << "accepted:\n" << c.text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "bad.yaml") << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    if (!c.message.empty()) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
}

TEST(ProblemFiles, RejectsBadLadderInput) {
  const std::string v = ReadText(Problems("paper-ladder-0.6.yaml"));
  ExpectRejected({"unknown top-level key", Replace(v, "kind: ladder\n", "kind: ladder\nseed: 3\n"), "seed", "unknown key"});
  ExpectRejected({"unknown key in a section", Replace(v, "  condition: symmetric\n", "  condition: symmetric\n  height: 0 m\n"),
                  "ladder.height", "unknown key"});
  ExpectRejected({"repeated key", Replace(v, "  tolerance: 0.02 m\n", "  tolerance: 0.02 m\n  tolerance: 0.03 m\n"),
                  "capture.tolerance", "twice"});
  ExpectRejected({"no unit", Replace(v, "spacing: 0.6 m", "spacing: 0.6"), "ladder.spacing", "unit"});
  ExpectRejected({"wrong unit", Replace(v, "spacing: 0.6 m", "spacing: 0.6 rad"), "ladder.spacing", ""});
  ExpectRejected({"spacing 0", Replace(v, "spacing: 0.6 m", "spacing: 0 m"), "ladder.spacing", "> 0"});
  ExpectRejected({"family of one", Replace(v, "spacing: 0.6 m", "spacing: {from: 0.3 m, to: 0.9 m, count: 1}"),
                  "ladder.spacing.count", "integer"});
  ExpectRejected({"family backwards", Replace(v, "spacing: 0.6 m", "spacing: {from: 0.9 m, to: 0.3 m, count: 5}"),
                  "ladder.spacing", "from < to"});
  ExpectRejected({"list with a bad item", Replace(v, "spacing: 0.6 m", "spacing: [0.5 m, fast]"), "ladder.spacing[1]", ""});
  ExpectRejected({"unknown condition", Replace(v, "condition: symmetric", "condition: sym"), "ladder.condition", "sym"});
  ExpectRejected({"tolerance out of range", Replace(v, "tolerance: 0.02 m", "tolerance: 0.5 m"), "capture.tolerance",
                  "out of range"});
  ExpectRejected({"rtol out of range", Replace(v, "rtol: 1e-9", "rtol: 1"), "integrator.rtol", "out of range"});
  ExpectRejected({"rtol not a number", Replace(v, "rtol: 1e-9", "rtol: nan"), "integrator.rtol", ""});
  ExpectRejected({"unknown kind", Replace(v, "kind: ladder", "kind: rope"), "kind", "rope"});
  ExpectRejected({"no kind", Replace(v, "kind: ladder\n", ""), "kind", "missing"});
  ExpectRejected({"no name", Replace(v, "problem: paper-ladder-0.6\n", ""), "problem", "missing"});
  ExpectRejected({"no plant", Replace(v, "  plant: table1\n", "  controller: table1\n"), "models.plant", "missing"});
  ExpectRejected({"no section", Replace(Replace(v, "ladder:\n  spacing: 0.6 m\n", ""), "  condition: symmetric\n", ""),
                  "ladder", "missing"});
  ExpectRejected({"the other kind's section", Replace(v, "capture:\n", "swingup: {spacing: 0.6 m}\ncapture:\n"),
                  "swingup", "only for kind"});
  ExpectRejected({"not a map", "- 1\n- 2\n", "", "YAML map"});
  ExpectRejected({"syntax error", Replace(v, "spacing: 0.6 m", "spacing: [0.6 m"), "line 11, column 12", "YAML syntax error"});
}

// Text that is not UTF-8 is refused, naming the field: ProblemToYaml could not write it back
// (yaml-cpp's writer puts U+FFFD for such bytes). fuzz_problem found it (a plant "tabl\xe51");
// fuzz/corpus/problem/regress-*.
TEST(ProblemFiles, RejectsTextThatIsNotUtf8) {
  const std::string v = ReadText(Problems("paper-ladder-0.6.yaml"));
  ExpectRejected({"plant", Replace(v, "plant: table1", "plant: tabl\xe5" "1"), "models.plant", "not UTF-8"});
  ExpectRejected({"name", Replace(v, "problem: paper-ladder-0.6", "problem: \"paper \\uFDD0\""), "problem", "not UTF-8"});
}

TEST(ProblemFiles, RejectsBadSwingUpInput) {
  const std::string v = ReadText(Problems("paper-swingup-0.6.yaml"));
  ExpectRejected({"two spacings", Replace(v, "  spacing: 0.6 m\n", "  spacing: [0.6 m, 0.5 m]\n"), "swingup.spacing", ""});
  ExpectRejected({"gains and search", Replace(v, "  horizon: 15 s\n", "  horizon: 15 s\n  gains: {ke: 0.4 s/rad^2}\n"),
                  "swingup.search", "not both"});
  ExpectRejected({"neither gains nor search",
                  Replace(v,
                          "  search:\n    ke: {from: 0.01 s/rad^2, to: 1.5 s/rad^2}\n    energy_ratio: {from: 0.9, to: 1.3}\n"
                          "    objective: time\n    seed: 1\n",
                          ""),
                  "swingup.gains", "missing"});
  ExpectRejected({"search box backwards", Replace(v, "{from: 0.01 s/rad^2, to: 1.5 s/rad^2}", "{from: 1.5 s/rad^2, to: 0.01 s/rad^2}"),
                  "swingup.search.ke", "from < to"});
  ExpectRejected({"ke in the wrong unit", Replace(v, "from: 0.01 s/rad^2", "from: 0.01 s"), "swingup.search.ke.from", ""});
  ExpectRejected({"unknown objective", Replace(v, "objective: time", "objective: fastest"), "swingup.search.objective",
                  "fastest"});
  ExpectRejected({"seed not an integer", Replace(v, "seed: 1", "seed: 1.5"), "swingup.search.seed", "integer"});
  ExpectRejected({"zero kick", Replace(v, "voltage: 3 V", "voltage: 0 V"), "swingup.kick.voltage", "non-zero"});
  // A pulse of 0 s was read as the default ideal impulse (0.5 rad/s), its voltage dropped; found
  // by fuzz_problem's round trip (fuzz/corpus/problem/regress-pulse-of-zero-seconds.yaml).
  ExpectRejected({"pulse of 0 s", Replace(v, "duration: 0.1 s", "duration: 0.0 s"), "swingup.kick.duration", "> 0 s"});
  ExpectRejected({"pulse of -0.1 s", Replace(v, "duration: 0.1 s", "duration: -0.1 s"), "swingup.kick.duration", "> 0 s"});
  ExpectRejected({"kick with speed and voltage", Replace(v, "{voltage: 3 V, duration: 0.1 s}", "{voltage: 3 V, speed: 1 rad/s}"),
                  "swingup.kick.voltage", "unknown key"});
  ExpectRejected({"horizon out of range", Replace(v, "horizon: 15 s", "horizon: 1000 s"), "swingup.horizon", "out of range"});
  ExpectRejected({"unknown side", Replace(v, "side: front", "side: left"), "swingup.side", "left"});
  ExpectRejected({"margin above 1", Replace(v, "limit_margin: 0.9", "limit_margin: 1.2"), "swingup.limit_margin",
                  "out of range"});
  ExpectRejected({"omega 0", Replace(v, "  horizon: 15 s\n", "  horizon: 15 s\n  omega: 0 rad/s\n"), "swingup.omega",
                  "out of range"});
}

TEST(ProblemFiles, RefusesADirectoryOrAMissingFileNamingIt) {
  for (const std::string& path : {std::string(BRACHIO_SOURCE_DIR) + "/problems", std::string("/nonexistent/p.yaml")}) {
    try {
      design::LoadProblem(path);
      ADD_FAILURE() << "accepted " << path;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path);
    }
  }
}

// --- models ------------------------------------------------------------------------------------

// A model file named by a problem is found relative to the problem file, wherever the command
// runs; an unknown preset or a missing file is the problem's field.
TEST(ProblemModels, ModelPathsAreRelativeToTheProblemFile) {
  const fs::path dir = fs::temp_directory_path() / ("brachio_problem_" + std::to_string(::getpid()));
  fs::create_directories(dir / "models");
  fs::copy_file(Problems("models/table1.yaml"), dir / "models" / "robot.yaml", fs::copy_options::overwrite_existing);
  const std::string text = Replace(ReadText(Problems("paper-ladder-0.6.yaml")), "plant: table1", "plant: models/robot.yaml");
  std::ofstream(dir / "p.yaml") << text;
  const design::DesignProblem p = design::LoadProblem((dir / "p.yaml").string());
  const design::ProblemModels m = design::LoadModels(p);
  EXPECT_EQ(m.plant.parameters, brachio::model::LoadModel("table1").parameters);
  EXPECT_EQ(m.controller.parameters, m.plant.parameters);

  design::DesignProblem missing = p;
  missing.plant = "models/none.yaml";
  try {
    design::LoadModels(missing);
    ADD_FAILURE() << "accepted a missing model";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), (dir / "p.yaml").string());
    EXPECT_EQ(e.field(), "models.plant");
  }
  design::DesignProblem far = p;
  far.spacings.values = {1.2};
  try {
    design::LoadModels(far);
    ADD_FAILURE() << "accepted an unreachable bar";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "ladder.spacing");
    EXPECT_NE(e.message().find("unreachable"), std::string::npos);
  }
  fs::remove_all(dir);
}

// --- solving and configs -----------------------------------------------------------------------

// The shipped ladder problem designs the paper's ω (3.36 rad/s to the printed digits) and its
// config records the problem file and the file's SHA-256.
TEST(ProblemSolve, PaperLadderGivesThePapersOmegaAndAConfigThatNamesTheProblem) {
  const design::DesignProblem p = design::LoadProblem(Problems("paper-ladder-0.6.yaml"));
  const design::ProblemModels m = design::LoadModels(p);
  const design::LadderSolution s = design::SolveLadder(p, m, {});
  ASSERT_TRUE(s.converged());
  EXPECT_NEAR(s.rungs.designs[0].omega, 3.36, 0.005);  // the paper prints 3.36
  const brachio::config::ControllerConfig c = design::ToControllerConfig(p, m, s, "problem_test");
  EXPECT_EQ(c.provenance.problem, p.source);
  EXPECT_EQ(c.provenance.problem_sha256, p.sha256);
  EXPECT_EQ(c.provenance.condition, "symmetric");
  ASSERT_EQ(c.rungs.size(), 1u);
  EXPECT_EQ(c.rungs[0].omega, s.rungs.designs[0].omega);
  EXPECT_FALSE(c.swingup.has_value());
}

// The irregular-ladder rule: rung i starts from the bar spacings[i − 1] behind; where the two
// spacings differ the symmetric orbit does not exist and the rung is designed for reach, and
// each rung's orbit then meets its own bar.
TEST(ProblemSolve, IrregularLadderRungsStartFromTheBarBehind) {
  const brachio::model::RobotModel table1 = brachio::model::LoadModel("table1");
  const design::LadderRungs r =
      design::DesignLadderRungs(design::LadderProblemFor(table1, 0.5), brachio::world::Ladder::FromSpacings({0.5, 0.6, 0.55}),
                                design::LadderOptions{});
  ASSERT_TRUE(r.converged());
  EXPECT_EQ(r.conditions[0], design::LadderCondition::kSymmetric);
  EXPECT_EQ(r.conditions[1], design::LadderCondition::kReach);
  EXPECT_EQ(r.conditions[2], design::LadderCondition::kReach);
  for (std::size_t i = 0; i < 3; ++i) {
    // A reach rung arrives at its bar's distance; the symmetric one within its few-mm miss.
    EXPECT_LT(r.designs[i].capture_error, 0.02) << i;
  }
  // Rung 2 starts from 0.6 m behind: designing it alone from 0.55 m gives another ω.
  const design::LadderDesign alone = design::DesignLadder(design::LadderProblemFor(table1, 0.55), {});
  EXPECT_GT(std::abs(alone.omega - r.designs[2].omega), 1e-4);
}

// A family has no single config; a swing-up config needs the pulse kick and the bar ahead.
TEST(ProblemSolve, ConfigsOnlyForWhatTheRuntimeCanRun) {
  design::DesignProblem family = design::LoadProblem(Problems("paper-ladder-0.6.yaml"));
  family.spacings = design::Spacings::Family(0.5, 0.6, 3);
  EXPECT_THROW(design::RequireConfigurable(family), InputError);
  design::DesignProblem swing = design::LoadProblem(Problems("paper-swingup-0.6.yaml"));
  swing.side = design::CaptureSide::kEither;
  EXPECT_THROW(design::RequireConfigurable(swing), InputError);
  EXPECT_NO_THROW(design::RequireConfigurable(design::ForConfig(swing)));  // either → the bar ahead
  swing.kick = design::Kick{};  // an ideal impulse
  EXPECT_THROW(design::RequireConfigurable(design::ForConfig(swing)), InputError);
}

}  // namespace
