// `brachio model import`, `model export` and `crosscheck` end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "brachio/model/model_io.h"
#include "cli_harness.h"

namespace {

using brachio::testing::ReadText;

class InteropCli : public brachio::testing::CliTest {};

std::string Urdf() { return std::string(BRACHIO_SOURCE_DIR) + "/tests/data/acromonk/acromonk.urdf"; }
std::string License() { return std::string(BRACHIO_SOURCE_DIR) + "/tests/data/acromonk/LICENSE"; }

TEST_F(InteropCli, ImportOfTheAcromonkUrdfIsThePreset) {
  const auto r = Run({"model", "import", Urdf(), "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "--tip-frame",
                      "hook_2", "--notice", License(), "-o", "acromonk.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.out.find("plane yz"), std::string::npos) << r;
  const brachio::model::RobotModel imported = brachio::model::LoadModel((work_ / "acromonk.yaml").string());
  const brachio::model::RobotModel preset = brachio::model::LoadModel("acromonk");
  EXPECT_TRUE(imported.parameters == preset.parameters);
  EXPECT_TRUE(imported.limits == preset.limits);
  EXPECT_EQ(imported.name, "acromonk");
  // The model file starts with the licence, and its provenance names the URDF and its hash.
  const std::string text = ReadText(work_ / "acromonk.yaml");
  EXPECT_EQ(text.rfind("# This model is derived from", 0), 0u);
  EXPECT_NE(text.find("# BSD 3-Clause License"), std::string::npos);
  EXPECT_NE(text.find("\"urdf_sha256\": \"ee6364dc13a02be1dbdfd30e1775093733b172eb961b635585a3aaa333139817\""),
            std::string::npos);
}

TEST_F(InteropCli, ImportJsonReportsTheReduction) {
  const auto r = Run({"model", "import", Urdf(), "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "--tip-frame",
                      "hook_2", "-o", "a.yaml", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["plane"], "yz");
  EXPECT_EQ(j["link2"]["links"], (nlohmann::json{"link_2", "IMU", "hook_2"}));
  EXPECT_NEAR(j["theta1_offset"].get<double>(), -std::atan2(0.02, 0.31401) - (1.5708 - M_PI / 2), 1e-15);
  EXPECT_NEAR(j["parameters"]["m2"].get<double>(), 0.631065, 1e-12);
  EXPECT_EQ(j["ignored_links"], (nlohmann::json{"Base", "stick_1", "stick_2", "world"}));
  EXPECT_GT(j["offset_gravity_torque"].get<double>(), 0.0);
}

TEST_F(InteropCli, ExportThenImportGivesTheSameModel) {
  auto r = Run({"model", "export", "table1", "--urdf", "t.urdf", "--spacing", "0.6"});
  ASSERT_EQ(r.exit_code, 0) << r;
  r = Run({"model", "export", "table1", "--mjcf", "t.xml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(ReadText(work_ / "t.xml").find("<mujoco model=\"table1\">"), std::string::npos);
  r = Run({"model", "import", "t.urdf", "--pivot-link", "link1", "--elbow-joint", "elbow", "--tip-frame", "gripper",
           "--torque-constant", "1.752", "--name", "table1", "-o", "t.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const auto back = brachio::model::LoadModel((work_ / "t.yaml").string());
  const auto table1 = brachio::model::LoadModel("table1");
  for (const auto& f : brachio::model::ParameterFields()) {
    EXPECT_NEAR(back.parameters.*f.member, table1.parameters.*f.member, 1e-14) << f.name;
  }
  for (const auto& f : brachio::model::LimitFields()) {
    EXPECT_NEAR(back.limits.*f.member, table1.limits.*f.member, 1e-14) << f.name;
  }
}

// --config C exports the bars of C's ladder, here listed at different heights (a designed
// config with its spacing list replaced by bars): every bar a site at its point less the
// pivot bar's (bar 1); --spacing keeps its three bars at one height.
TEST_F(InteropCli, ExportOfAConfigsLadderHasItsBarsAtTheirPoints) {
  auto r = Run({"design", "ladder", "--spacing", "0.5,0.6,0.55", "-o", "c.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  std::string text = ReadText(work_ / "c.yaml");
  const std::size_t at = text.find("  spacing: [");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, text.find('\n', at) - at,
               "  bars:\n    - {x: 0 m, y: 0 m}\n    - {x: 0.5 m, y: 0.125 m}\n    - {x: 1.125 m, y: -0.0625 m}\n"
               "    - {x: 1.75 m, y: 0 m}\n    - {x: 2.25 m, y: 0.0625 m}");
  brachio::testing::WriteText(work_ / "h.yaml", text);
  r = Run({"model", "export", "table1", "--mjcf", "h.xml", "--config", "h.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.out.find("5 bars"), std::string::npos) << r;
  const std::string xml = ReadText(work_ / "h.xml");
  for (const char* site : {"name=\"bar_pivot\" pos=\"0 0 0\"", "name=\"bar_behind\" pos=\"0 -0.5 -0.125\"",
                           "name=\"bar_ahead\" pos=\"0 0.625 -0.1875\"", "name=\"bar_3\" pos=\"0 1.25 -0.125\"",
                           "name=\"bar_4\" pos=\"0 1.75 -0.0625\""}) {
    EXPECT_NE(xml.find(site), std::string::npos) << site << "\n" << xml;
  }
  r = Run({"model", "export", "table1", "--urdf", "s.urdf", "--spacing", "0.6"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const std::string urdf = ReadText(work_ / "s.urdf");
  EXPECT_NE(urdf.find("<origin xyz=\"0 -0.6 0\""), std::string::npos) << urdf;
  EXPECT_NE(urdf.find("<origin xyz=\"0 0.6 0\""), std::string::npos) << urdf;
  EXPECT_EQ(urdf.find("bar_3"), std::string::npos) << urdf;
}

TEST_F(InteropCli, CrosscheckJsonHasTheDifferenceTheVersionAndTheStep) {
  const auto r = Run({"crosscheck", "point-mass", "--duration", "1", "--goal", "1e-5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["mujoco_version"], "2.2.2");
  EXPECT_EQ(j["step"], 1e-4);
  EXPECT_LE(j["max_angle_difference"].get<double>(), 1e-5);
  EXPECT_TRUE(j["goal_met"].get<bool>());
  EXPECT_EQ(j["runs"].size(), 3u);
  EXPECT_GT(j["timing"]["mujoco_step"].get<double>(), 0.0);
  EXPECT_GT(j["timing"]["brachio_seconds"].get<double>(), 0.0);
}

TEST_F(InteropCli, CrosscheckMissingTheGoalExitsOne) {
  // With Coulomb friction the engines differ by about 1e-3 rad from this state: a goal of 1e-6
  // is not met, which is a result (exit 1), not bad input.
  const auto r = Run({"crosscheck", "table1", "--initial", "0.5,0,0,0", "--no-timing", "--goal", "1e-6"});
  EXPECT_EQ(r.exit_code, 1) << r;
  EXPECT_NE(r.out.find("NOT met"), std::string::npos) << r;
}

// The README's AcroMonk runs: its ladder and swing-up problems designed, and the configs run
// through the runtime on the simulated robot (lock-step, seeded: the same numbers every time).
TEST_F(InteropCli, AcromonkLadderAndSwingUpRunThroughTheRuntime) {
  const std::string problems = std::string(BRACHIO_SOURCE_DIR) + "/problems/";
  auto r = Run({"design", problems + "acromonk-ladder-0.34.yaml", "-o", "ladder.yaml", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["omega"].get<double>(), 4.638993, 1e-6);
  EXPECT_LT(j["peak_voltage"].get<double>(), 0.5);  // N*m: 0.426, against 16
  r = Run({"run", "ladder.yaml", "--robot", "sim", "--start", "ceiling", "--rungs", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["outcome"], "completed");
  EXPECT_EQ(j["rungs_completed"], 3);
  EXPECT_NEAR(j["duration"].get<double>(), 2.928, 0.002);  // 1465 ticks at 500 Hz

  r = Run({"design", problems + "acromonk-swingup-0.34.yaml", "-o", "swingup.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  r = Run({"run", "swingup.yaml", "--robot", "sim", "--start", "hanging", "--rungs", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["outcome"], "completed");
  EXPECT_EQ(j["rungs_completed"], 3);
  EXPECT_LT(j["peak_voltage"].get<double>(), 1.0);  // N*m: 0.888
}

}  // namespace
