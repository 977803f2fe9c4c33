// Model interchange: the URDF import (AcroMonk against hand-computed values and the shipped
// preset), export -> import round trips for every preset, and the MuJoCo cross-check's goals.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "brachio/common/error.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/ladder.h"
#include "brachio/interop/crosscheck.h"
#include "brachio/interop/export.h"
#include "brachio/interop/urdf_import.h"
#include "brachio/io/hash.h"
#include "brachio/io/read_file.h"
#include "brachio/model/model_io.h"
#include "brachio/sim/simulator.h"
#include "interop/mujoco_adapter_internal.h"
#include "test_models.h"

namespace {

using namespace brachio;

std::string AcromonkUrdf() { return std::string(BRACHIO_SOURCE_DIR) + "/tests/data/acromonk/acromonk.urdf"; }

interop::UrdfImportOptions AcromonkOptions() {
  interop::UrdfImportOptions o;
  o.pivot_link = "hook_1";
  o.elbow_joint = "joint_1";
  o.tip_frame = "hook_2";
  return o;
}

// --- AcroMonk ----------------------------------------------------------------------------------------

TEST(UrdfImport, AcromonkMatchesHandComputedReduction) {
  const interop::UrdfImport r = interop::ImportUrdf(AcromonkUrdf(), AcromonkOptions());
  const model::Parameters& p = r.model.parameters;
  EXPECT_EQ(r.plane, "yz");
  EXPECT_EQ(r.pivot_joint, "virtul_joint_hook_1");
  // Joint to joint in the y-z plane: the elbow sits at (y, z) = (0.31401, -0.02) in hook_1's
  // frame (x, along the axis, does not count), and the hook_2 frame the same in link_2's.
  const double l = std::hypot(0.31401, 0.02);
  EXPECT_NEAR(p.l1, l, 1e-15);
  EXPECT_EQ(p.l1, p.l2);
  EXPECT_NEAR(p.m1, 1.0419, 1e-15);
  EXPECT_NEAR(p.m2, 0.49759 + 0.1009 + 0.032575, 1e-15);
  // Link 1 is hook_1 alone: its COM (y, z) = (0.23347, -0.020697) projected on the link axis.
  const Eigen::Vector2d u1(0.31401 / l, -0.02 / l), c1(0.23347, -0.020697);
  EXPECT_NEAR(p.lc1, c1.dot(u1), 1e-15);
  EXPECT_NEAR(r.link1.com_offset, u1.x() * c1.y() - u1.y() * c1.x(), 1e-15);
  EXPECT_NEAR(p.I1, 0.0017085, 1e-15);  // ixx, about its own COM, no other part
  // The pivot joint's rpy is -1.5708 about x, 3.7e-6 rad short of -pi/2: down in hook_1's frame
  // is that far off +y.
  EXPECT_NEAR(r.theta1_offset, -std::atan2(0.02, 0.31401) - (1.5708 - M_PI / 2), 1e-15);
  EXPECT_NEAR(r.theta2_offset, 0.0, 1e-15);

  // Link 2: link_2 + IMU (rpy 0 1.5708 0) + hook_2, combined about their COM, about x. An
  // independent computation with Eigen's AngleAxis (the importer composes quaternions).
  struct Part {
    double m;
    Eigen::Vector3d origin, com;
    Eigen::Matrix3d R, I;
  };
  const auto tensor = [](double xx, double xy, double xz, double yy, double yz, double zz) {
    Eigen::Matrix3d I;
    I << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return I;
  };
  const std::vector<Part> parts = {
      {0.49759, Eigen::Vector3d::Zero(), {0.00039594, 0.091773, 3.1856E-05}, Eigen::Matrix3d::Identity(),
       tensor(0.00099182, -2.7785E-06, -1.7253E-10, 0.0003858, -2.3071E-08, 0.00063822)},
      {0.032575, {0.00959, 0.15306, 0.0015645}, {0.0071635, -0.0014434, 0.00087298},
       Eigen::AngleAxisd(1.5708, Eigen::Vector3d::UnitY()).toRotationMatrix(),
       tensor(1.2236E-05, -3.9023E-07, -5.1339E-07, 8.4139E-06, 3.5873E-07, 2.0142E-05)},
      {0.1009, {-0.0221, 0.31401, -0.02}, {0.0236, -0.035143, 0.027199}, Eigen::Matrix3d::Identity(),
       tensor(0.00014182, -1.0624E-11, 5.6845E-12, 3.885E-05, -4.3578E-06, 0.00011814)},
  };
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  for (const Part& q : parts) {
    mass += q.m;
    com += q.m * (q.origin + q.R * q.com);
  }
  com /= mass;
  double I2 = 0.0;
  for (const Part& q : parts) {
    const Eigen::Vector3d c = q.origin + q.R * q.com - com;
    I2 += (q.R * q.I * q.R.transpose())(0, 0) + q.m * (c.y() * c.y() + c.z() * c.z());
  }
  const Eigen::Vector2d u2(0.31401 / l, -0.02 / l);
  EXPECT_NEAR(p.I2, I2, 1e-15);
  EXPECT_NEAR(p.lc2, u2.dot(Eigen::Vector2d(com.y(), com.z())), 1e-15);
  EXPECT_NEAR(r.link2.com_offset, u2.x() * com.z() - u2.y() * com.y(), 1e-15);

  // Friction: the URDF has none; K: a torque-controlled motor; limits from joint_1's <limit>.
  EXPECT_EQ(p.d1, 0.0);
  EXPECT_EQ(p.c2, 0.0);
  EXPECT_EQ(p.K, 1.0);
  EXPECT_EQ(r.model.limits.voltage, 16.0);
  EXPECT_EQ(r.model.limits.elbow_speed, 43.0);
  EXPECT_EQ(r.model.limits.theta2, 3.1415926);
  // The offsets' gravity torque: g (m1 |o1| + m2 |o2|).
  EXPECT_NEAR(r.offset_gravity_torque, 9.81 * (p.m1 * std::abs(r.link1.com_offset) + p.m2 * std::abs(r.link2.com_offset)),
              1e-14);
  EXPECT_LT(r.offset_gravity_fraction, 0.03);  // measured 2.2 %
}

TEST(UrdfImport, ThePresetIsTheImportOfTheShippedUrdf) {
  const interop::UrdfImport r = interop::ImportUrdf(AcromonkUrdf(), AcromonkOptions());
  const model::RobotModel preset = model::LoadModel("acromonk");
  EXPECT_TRUE(r.model.parameters == preset.parameters);
  EXPECT_TRUE(r.model.limits == preset.limits);
  // The preset's provenance names the URDF's hash: the copy in tests/data is the same file.
  std::string hash;
  for (const auto& [key, text] : preset.provenance) {
    if (key == "urdf_sha256") hash = text;
  }
  EXPECT_EQ(hash, r.urdf_sha256);
  EXPECT_EQ(hash, io::Sha256Hex(io::ReadRegularFile(AcromonkUrdf(), "URDF")));
  // The licence travels with the preset.
  const std::string text = io::ReadRegularFile(std::string(BRACHIO_SOURCE_DIR) + "/problems/models/acromonk.yaml", "m");
  EXPECT_NE(text.find("# BSD 3-Clause License"), std::string::npos);
  EXPECT_NE(text.find("# Copyright (c) 2022, underactuated-robotics / release_version"), std::string::npos);
  EXPECT_NE(text.find("DAMAGE."), std::string::npos);
}

TEST(UrdfImport, FlagsAndABaseModelFillWhatTheUrdfLacks) {
  interop::UrdfImportOptions o = AcromonkOptions();
  o.d1 = 0.01;
  o.c2 = 0.05;
  o.K = 2.0;
  o.base = model::LoadModel("table1");
  const interop::UrdfImport r = interop::ImportUrdf(AcromonkUrdf(), o);
  const model::Parameters& p = r.model.parameters;
  EXPECT_EQ(p.d1, 0.01);
  EXPECT_EQ(p.c2, 0.05);
  EXPECT_EQ(p.d2, 0.14);  // table1's
  EXPECT_EQ(p.c1, 0.02);  // table1's
  EXPECT_EQ(p.K, 2.0);
  EXPECT_EQ(r.model.limits.voltage, 8.0);  // 16 N*m effort / K
}

TEST(UrdfImport, TipAsAPointEqualsTheTipFrame) {
  interop::UrdfImportOptions o = AcromonkOptions();
  o.tip_frame.reset();
  o.tip_point = Eigen::Vector3d(-0.0221, 0.31401, -0.02);
  const interop::UrdfImport r = interop::ImportUrdf(AcromonkUrdf(), o);
  EXPECT_NEAR(r.model.parameters.l2, interop::ImportUrdf(AcromonkUrdf(), AcromonkOptions()).model.parameters.l2, 1e-15);
}

// --- AcroMonk's ladder --------------------------------------------------------------------------------------

TEST(Acromonk, LadderStartHasBothHooksOnTheBars) {
  const model::Parameters p = model::LoadModel("acromonk").parameters;
  const model::State x = model::LadderStartState(p, 0.34);
  const Eigen::Vector2d g = model::GripperPosition(p, x.head<2>());
  EXPECT_NEAR(g.x(), -0.34, 1e-12);
  EXPECT_NEAR(g.y(), 0.0, 1e-12);
}

TEST(Acromonk, SymmetricLadderDesignMatchesAnIndependentBisection) {
  const model::RobotModel m = model::LoadModel("acromonk");
  const design::LadderProblem problem = design::LadderProblemFor(m, 0.34);
  const design::LadderDesign d = design::DesignLadder(problem, design::LadderOptions{});
  ASSERT_TRUE(d.report.converged()) << d.report.message;
  EXPECT_TRUE(d.within_limits);
  // The symmetric condition θ2(π/(2ω)) = 0 by bisection on independent runs of the ladder law.
  const auto theta2_at_midpoint = [&](double w) {
    control::LawVoltage law(control::TargetDynamicsLaw(m.parameters, control::TargetDynamics::Ladder(w)));
    sim::SimulationOptions o;
    o.t_final = 0.5 * M_PI / w;
    o.output_rate = 0.0;
    o.integrator.rtol = o.integrator.atol = 1e-11;
    o.stop_at_capture = false;
    o.stop_at_joint_limit = false;
    return sim::Simulate(m.parameters, law, model::LadderStartState(m.parameters, 0.34), o).final_state[1];
  };
  double lo = 0.8 * d.omega, hi = 1.2 * d.omega;
  ASSERT_LT(theta2_at_midpoint(lo) * theta2_at_midpoint(hi), 0.0);
  while (hi - lo > 1e-10) {
    const double mid = 0.5 * (lo + hi);
    (theta2_at_midpoint(mid) > 0.0) == (theta2_at_midpoint(lo) > 0.0) ? lo = mid : hi = mid;
  }
  EXPECT_NEAR(d.omega, 0.5 * (lo + hi), 1e-6);
  // Lossless (the URDF has no friction): the neutral orbit arrives at the bar at rest.
  EXPECT_LT(d.capture_error, 1e-6);
  EXPECT_LT(d.arrival_speed, 1e-6);
  EXPECT_NEAR(d.omega, 4.638993, 1e-6);  // measured; the README quotes it
}

// --- export -> import ----------------------------------------------------------------------------------

TEST(Export, UrdfRoundTripGivesTheSameParametersForEveryPreset) {
  for (const std::string& name : brachio::testing::Presets()) {
    SCOPED_TRACE(name);
    const model::RobotModel m = model::LoadModel(name);
    interop::ExportOptions eo;
    eo.bars = interop::ExportBars(brachio::world::Ladder::Regular(0.3));
    const std::string urdf = interop::ToUrdf(m, eo);
    interop::UrdfImportOptions o;
    o.pivot_link = "link1";
    o.elbow_joint = "elbow";
    o.tip_frame = "gripper";
    o.K = m.parameters.K;
    const interop::UrdfImport r = interop::ImportUrdfText(urdf, name + ".urdf", o);
    for (const auto& f : model::ParameterFields()) {
      const double want = m.parameters.*f.member, got = r.model.parameters.*f.member;
      // The reduction composes rotations and sums parts: a few ulps.
      EXPECT_NEAR(got, want, 1e-14 * std::max(1.0, std::abs(want))) << f.name;
    }
    for (const auto& f : model::LimitFields()) {
      const double want = m.limits.*f.member, got = r.model.limits.*f.member;
      EXPECT_NEAR(got, want, 1e-14 * std::max(1.0, std::abs(want))) << f.name;  // voltage = (K v)/K
    }
    EXPECT_EQ(r.plane, "yz");
    EXPECT_NEAR(r.theta1_offset, 0.0, 1e-15);
    EXPECT_NEAR(r.link1.com_offset, 0.0, 1e-15);
    EXPECT_EQ(r.ignored, (std::vector<std::string>{"bar", "bar_ahead", "bar_behind"}));
  }
}

TEST(Export, MjcfNamesEveryPartAndLoadsInMujoco) {
  const model::RobotModel m = model::LoadModel("table1");
  interop::ExportOptions eo;
  eo.bars = interop::ExportBars(brachio::world::Ladder::Regular(0.6));
  const std::string xml = interop::ToMjcf(m, eo);
  for (const char* part : {"integrator=\"RK4\"", "name=\"pivot\"", "name=\"elbow\"", "damping=\"0.14\"",
                           "frictionloss=\"0.45\"", "gear=\"1.752\"", "ctrlrange=\"-10 10\"", "name=\"bar_ahead\"",
                           "pos=\"0 0.6 0\"", "name=\"gripper\"", "mass=\"3.499\""}) {
    EXPECT_NE(xml.find(part), std::string::npos) << part;
  }
  // Loading it is what the cross-check does: a model MuJoCo refuses is a failed result.
  interop::CrosscheckOptions o;
  o.duration = 0.1;
  o.timing = false;
  EXPECT_TRUE(interop::Crosscheck(m, o).ok);
}

// A ladder of bars at different heights (dyadic coordinates, so every offset is exact): each bar
// a site (MJCF) or a fixed link (URDF) at (0, x, y) less the pivot bar's (bar 1) point, the
// robot hanging from the pivot at the origin; a regular ladder exports its bars 0 to 2.
TEST(Export, BarsOfALadderAtDifferentHeightsAreWhereItPutsThem) {
  const model::RobotModel m = model::LoadModel("table1");
  const world::Ladder ladder =
      world::Ladder::FromBars({{0.0, 0.0}, {0.5, 0.125}, {1.25, -0.0625}, {1.875, 0.0625}});
  interop::ExportOptions eo;
  eo.bars = interop::ExportBars(ladder);
  ASSERT_EQ(eo.bars.size(), 4u);
  const std::string xml = interop::ToMjcf(m, eo);
  for (const char* site : {"<site name=\"bar_pivot\" pos=\"0 0 0\"", "<site name=\"bar_behind\" pos=\"0 -0.5 -0.125\"",
                           "<site name=\"bar_ahead\" pos=\"0 0.75 -0.1875\"", "<site name=\"bar_3\" pos=\"0 1.375 -0.0625\""}) {
    EXPECT_NE(xml.find(site), std::string::npos) << site << "\n" << xml;
  }
  const std::string urdf = interop::ToUrdf(m, eo);
  for (const char* origin : {"<child link=\"bar_behind\"/>\n    <origin xyz=\"0 -0.5 -0.125\"",
                             "<child link=\"bar_ahead\"/>\n    <origin xyz=\"0 0.75 -0.1875\"",
                             "<child link=\"bar_3\"/>\n    <origin xyz=\"0 1.375 -0.0625\""}) {
    EXPECT_NE(urdf.find(origin), std::string::npos) << origin << "\n" << urdf;
  }
  // The bars are no part of the robot: the URDF reads back as the same model, the bars ignored.
  interop::UrdfImportOptions o;
  o.pivot_link = "link1";
  o.elbow_joint = "elbow";
  o.tip_frame = "gripper";
  o.K = m.parameters.K;
  const interop::UrdfImport r = interop::ImportUrdfText(urdf, "heights.urdf", o);
  EXPECT_EQ(r.ignored, (std::vector<std::string>{"bar", "bar_3", "bar_ahead", "bar_behind"}));
  EXPECT_NEAR(r.model.parameters.l1, m.parameters.l1, 1e-15);

  const std::vector<world::Point> regular = interop::ExportBars(world::Ladder::Regular(0.6));
  ASSERT_EQ(regular.size(), 3u);
  EXPECT_EQ(regular[0], (world::Point{0.0, 0.0}));
  EXPECT_EQ(regular[1], (world::Point{0.6, 0.0}));
  EXPECT_NEAR(regular[2].x, 1.2, 1e-15);
  interop::ExportOptions none;
  EXPECT_EQ(interop::ToMjcf(m, none).find("bar_ahead"), std::string::npos) << "no bars: the pivot bar only";
  // MuJoCo loads the model with its bars.
  EXPECT_NO_THROW(interop::internal::MujocoPlant plant(xml));
}

// --- the cross-check ------------------------------------------------------------------------------------

interop::CrosscheckResult Check(const std::string& name, bool coulomb, const std::string& voltage = "zero") {
  interop::CrosscheckOptions o;
  o.coulomb = coulomb;
  o.timing = false;
  o.voltage = control::ParseVoltageSpec(voltage, "--voltage");
  const interop::CrosscheckResult r = interop::Crosscheck(model::LoadModel(name), o);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.runs.size(), 3u);
  EXPECT_EQ(r.mujoco_version, "2.2.2");
  // Neither engine has the elbow stop here (a passive swing may fold the elbow round), so the
  // runs compare the free dynamics.
  return r;
}

// The goal is 1e-5 rad over 3 s; measured 2.0e-9 (point-mass: the 1e-14 kg*m^2 inertia MuJoCo
// needs, amplified by the chaotic ladder-start swing) and 5.9e-11 (Table 1): the tighter bounds
// catch a regression long before the goal does.
TEST(Crosscheck, PointMassAgreesWithMujoco) {
  const interop::CrosscheckResult r = Check("point-mass", true);
  EXPECT_LE(r.max_angle_difference, 1e-5);
  EXPECT_LE(r.max_angle_difference, 1e-7);
  for (const auto& run : r.runs) {
    // Lossless: both engines keep the energy (their residuals are the drift), J.
    EXPECT_LT(std::abs(run.energy_residual_brachio), 1e-8);
    EXPECT_LT(std::abs(run.energy_residual_mujoco), 1e-8);
  }
}

TEST(Crosscheck, Table1WithoutCoulombAgreesWithMujoco) {
  const interop::CrosscheckResult r = Check("table1", false);
  EXPECT_LE(r.max_angle_difference, 1e-5);
  EXPECT_LE(r.max_angle_difference, 1e-8);
}

TEST(Crosscheck, OpenLoopSineWithoutCoulombAgreesWithMujoco) {
  // The input is evaluated at every RK4 stage; held over a step it would cost an order of the step.
  const interop::CrosscheckResult r = Check("table1", false, "sin:2,0.5");
  EXPECT_LE(r.max_angle_difference, 1e-5);
  EXPECT_LE(r.max_angle_difference, 1e-8);
}

TEST(Crosscheck, AcromonkAgreesWithMujoco) {
  const interop::CrosscheckResult r = Check("acromonk", true, "sin:0.3,1");
  EXPECT_LE(r.max_angle_difference, 1e-5);
}

TEST(Crosscheck, CoulombFrictionIsWhereTheEnginesDiffer) {
  // MuJoCo's frictionloss is a soft constraint, brachio's stick-slip exact: the difference is the
  // models', 0.016 rad over 3 s from the default states, and does not shrink with the step.
  const interop::CrosscheckResult r = Check("table1", true);
  EXPECT_GT(r.max_angle_difference, 1e-3);
  EXPECT_LT(r.max_angle_difference, 0.05);
  interop::CrosscheckOptions o;
  o.step = 2.5e-5;
  o.timing = false;
  o.initial = {r.runs.front().initial};
  const double finer = interop::Crosscheck(model::LoadModel("table1"), o).max_angle_difference;
  EXPECT_NEAR(finer, r.runs.front().max_angle_difference, 0.2 * r.runs.front().max_angle_difference);
}

TEST(Crosscheck, TimesBothEnginesAtMatchedAccuracy) {
  interop::CrosscheckOptions o;
  o.coulomb = false;
  const interop::CrosscheckResult r = interop::Crosscheck(model::LoadModel("table1"), o);
  ASSERT_TRUE(r.timed);
  EXPECT_GT(r.timing.brachio_seconds, 0.0);
  EXPECT_GT(r.timing.mujoco_step, 0.0);
  EXPECT_LE(r.timing.mujoco_error, r.timing.brachio_error);
  EXPECT_TRUE(r.timing.converges);
}

TEST(Crosscheck, RefusesAStepThatDoesNotDivideTheSampleInterval) {
  interop::CrosscheckOptions o;
  o.step = 3e-4;
  EXPECT_THROW(interop::Crosscheck(model::LoadModel("table1"), o), InputError);
}

}  // namespace
