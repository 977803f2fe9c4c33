// The drive's terms and the centre-of-mass offsets in the export (MJCF, URDF), the MuJoCo
// cross-check and the URDF import's --model-com-offsets.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fmt/format.h>

#include <string>

#include "brachio/control/voltage_source.h"
#include "brachio/interop/crosscheck.h"
#include "brachio/interop/export.h"
#include "brachio/interop/urdf_import.h"
#include "brachio/model/model_io.h"
#include "cli_harness.h"
#include "interop/mujoco_adapter_internal.h"

#include <nlohmann/json.hpp>

namespace {

namespace interop = brachio::interop;
namespace model = brachio::model;

// table1 with an armature of 30 % of m22 and AcroMonk's centre-of-mass offsets (5.8, 8.8 mm).
model::RobotModel WithArmatureAndOffsets() {
  model::RobotModel m = model::LoadModel("table1");
  model::Parameters& p = m.parameters;
  p.Ia = 0.3 * (p.m2 * p.lc2 * p.lc2 + p.I2);
  p.e1 = 0.0058;
  p.e2 = 0.0088;
  return m;
}

interop::CrosscheckResult Check(const model::RobotModel& m, double extra_offset1 = 0.0, double extra_offset2 = 0.0) {
  interop::CrosscheckOptions o;
  o.coulomb = false;  // where the engines differ by construction (crosscheck.h)
  o.timing = false;
  o.voltage = brachio::control::ParseVoltageSpec("sin:2,0.5", "--voltage");
  o.com_offset1 = extra_offset1;
  o.com_offset2 = extra_offset2;
  const interop::CrosscheckResult r = interop::Crosscheck(m, o);
  EXPECT_TRUE(r.ok) << r.message;
  return r;
}

// MJCF: the elbow's armature, each inertial off its axis by e (+y: the counter-clockwise side at
// rest), and a drive lag as a filter actuator; MuJoCo loads it. A model without them writes
// neither attribute (the export is the old one).
TEST(DriveExport, MjcfWritesTheArmatureTheOffsetsAndTheLag) {
  model::RobotModel m = WithArmatureAndOffsets();
  m.parameters.Td = 0.02;
  const std::string xml = interop::ToMjcf(m, {});
  const std::string armature = "armature=\"" + fmt::format("{}", m.parameters.Ia) + "\"";
  for (const std::string& part : {armature, std::string("<inertial pos=\"0 0.0058 -0.414\""),
                                  std::string("<inertial pos=\"0 0.0088 -0.333\""),
                                  std::string("dyntype=\"filter\" dynprm=\"0.02\"")}) {
    EXPECT_NE(xml.find(part), std::string::npos) << part << "\n" << xml;
  }
  EXPECT_NO_THROW(interop::internal::MujocoPlant plant(xml));
  const std::string plain = interop::ToMjcf(model::LoadModel("table1"), {});
  EXPECT_EQ(plain.find("armature"), std::string::npos);
  EXPECT_EQ(plain.find("filter"), std::string::npos);
  EXPECT_NE(plain.find("<motor name=\"elbow\""), std::string::npos);
}

// brachio's dynamics with Ia and e on agree with MuJoCo's on the same model: a sine-driven
// swing from the three default states over 3 s, without Coulomb friction, within 1e-6 rad
// (table1 alone agrees to ~1e-9: interop_test). Leaving the offsets out of brachio's side only
// (MuJoCo's model has them) is visibly different: above 1e-3 rad, so the agreement is no accident.
TEST(DriveCrosscheck, ArmatureAndOffsetsAgreeWithMujoco) {
  const model::RobotModel m = WithArmatureAndOffsets();
  const interop::CrosscheckResult both = Check(m);
  model::RobotModel no_offsets = m;
  no_offsets.parameters.e1 = no_offsets.parameters.e2 = 0.0;
  const interop::CrosscheckResult mujoco_only = Check(no_offsets, 0.0058, 0.0088);
  model::RobotModel no_armature = m;
  no_armature.parameters.Ia = 0.0;
  const interop::CrosscheckResult without_ia = Check(no_armature);
  std::printf("[measured] crosscheck, Ia 30 %% of m22, e 5.8/8.8 mm, sin 2 V 0.5 Hz, 3 s: max |dtheta| %.3g rad (both "
              "models), %.3g rad (offsets in MuJoCo only), energy residual MuJoCo %.3g J; table1 with e only: %.3g rad\n",
              both.max_angle_difference, mujoco_only.max_angle_difference, both.runs[0].energy_residual_mujoco,
              without_ia.max_angle_difference);
  EXPECT_LT(both.max_angle_difference, 1e-6);
  EXPECT_LT(without_ia.max_angle_difference, 1e-6);
  EXPECT_GT(mujoco_only.max_angle_difference, 1e-3);
}

// A lag is left out of both engines (brachio's simulator has none): the cross-check of a model
// with Td is the one without, to the last bit.
TEST(DriveCrosscheck, TheLagIsLeftOutOfBoth) {
  model::RobotModel m = WithArmatureAndOffsets();
  const interop::CrosscheckResult without = Check(m);
  m.parameters.Td = 0.02;
  const interop::CrosscheckResult with = Check(m);
  EXPECT_EQ(with.max_angle_difference, without.max_angle_difference);
}

// URDF: the offsets are the inertial origins; the armature and the lag, which URDF cannot hold,
// are named in the opening comment. Imported with model_com_offsets the model comes back with
// its e1, e2 (to 1e-15 m) and nothing left out; without, e1 = e2 = 0 and the offsets reported.
TEST(DriveExport, UrdfOffsetsReadBackWithModelComOffsets) {
  model::RobotModel m = WithArmatureAndOffsets();
  m.parameters.Td = 0.005;
  const std::string urdf = interop::ToUrdf(m, {});
  EXPECT_NE(urdf.find("<origin xyz=\"0 0.0058 -0.414\""), std::string::npos) << urdf;
  EXPECT_NE(urdf.find("URDF has no armature"), std::string::npos) << urdf;
  EXPECT_NE(urdf.find("Td = 0.005 s"), std::string::npos) << urdf;
  EXPECT_NE(urdf.find("--torque-constant 1.752 --model-com-offsets"), std::string::npos) << urdf;  // how to read it back
  EXPECT_EQ(interop::ToUrdf(model::LoadModel("table1"), {}).find("armature"), std::string::npos);
  interop::UrdfImportOptions o;
  o.pivot_link = "link1";
  o.elbow_joint = "elbow";
  o.tip_frame = "gripper";
  o.K = m.parameters.K;
  const interop::UrdfImport reported = interop::ImportUrdfText(urdf, "offsets.urdf", o);
  EXPECT_EQ(reported.model.parameters.e1, 0.0);
  EXPECT_EQ(reported.model.parameters.e2, 0.0);
  EXPECT_NEAR(reported.link1.com_offset, 0.0058, 1e-15);
  EXPECT_NEAR(reported.link2.com_offset, 0.0088, 1e-15);
  EXPECT_GT(reported.offset_gravity_torque, 0.0);
  o.model_com_offsets = true;
  const interop::UrdfImport modelled = interop::ImportUrdfText(urdf, "offsets.urdf", o);
  EXPECT_NEAR(modelled.model.parameters.e1, 0.0058, 1e-15);
  EXPECT_NEAR(modelled.model.parameters.e2, 0.0088, 1e-15);
  EXPECT_NEAR(modelled.model.parameters.lc1, m.parameters.lc1, 1e-15);
  EXPECT_NEAR(modelled.offset_gravity_torque, 0.0, 1e-15);
  EXPECT_EQ(modelled.model.parameters.Ia, 0.0);  // URDF has none to read
}

// `brachio model import --model-com-offsets` on AcroMonk's URDF: e1, e2 are its centres of mass
// off the link axes (−5.815 and +8.817 mm, reported without the flag) and every other parameter is
// the preset's (the default import, which is unchanged); the cross-check of the imported model
// against MuJoCo's, whose links carry the same offsets, agrees to 1e-8 rad (measured 1.2e-9 rad;
// leaving them out of brachio's model differs by 1.06 rad: README, "The centres of mass off the
// link axes").
class DriveCli : public brachio::testing::CliTest {};

TEST_F(DriveCli, ImportModelComOffsetsThenCrosscheck) {
  const std::string urdf = std::string(BRACHIO_SOURCE_DIR) + "/tests/data/acromonk/acromonk.urdf";
  const auto r = Run({"model", "import", urdf, "--pivot-link", "hook_1", "--elbow-joint", "joint_1", "--tip-frame",
                      "hook_2", "--model-com-offsets", "-o", "a.yaml"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.out.find("modelled: e1, e2"), std::string::npos) << r;
  const model::RobotModel imported = model::LoadModel((work_ / "a.yaml").string());
  model::Parameters preset = model::LoadModel("acromonk").parameters;
  EXPECT_NEAR(imported.parameters.e1, -0.005815, 1e-6);
  EXPECT_NEAR(imported.parameters.e2, 0.008817, 1e-6);
  preset.e1 = imported.parameters.e1;
  preset.e2 = imported.parameters.e2;
  EXPECT_TRUE(imported.parameters == preset);
  const auto c = Run({"crosscheck", "a.yaml", "--no-timing", "--json"});
  ASSERT_EQ(c.exit_code, 0) << c;
  const double difference = nlohmann::json::parse(c.out)["max_angle_difference"].get<double>();
  std::printf("[measured] acromonk imported with --model-com-offsets, crosscheck: %.3g rad\n", difference);
  EXPECT_LT(difference, 1e-8);
}

}  // namespace
