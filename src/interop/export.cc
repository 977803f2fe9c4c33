#include "brachio/interop/export.h"

#include <fmt/format.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "brachio/common/version.h"

namespace brachio::interop {
namespace {

// Every number with enough digits to read back the same double.
std::string N(double v) { return fmt::format("{}", v == 0.0 ? 0.0 : v); }

std::string XmlEscaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A comment may not hold "--".
std::string CommentText(std::string text) {
  for (std::size_t at = text.find("--"); at != std::string::npos; at = text.find("--")) text.replace(at, 2, "- -");
  return text;
}

// A bar's name (include/brachio/interop/export.h): bar 0 behind the pivot, bar 2 ahead.
std::string BarName(std::size_t i) {
  if (i == 0) return "bar_behind";
  if (i == 1) return "bar_pivot";
  if (i == 2) return "bar_ahead";
  return fmt::format("bar_{}", i);
}

// Each bar but the pivot as its name and its offset from the pivot bar, m.
std::vector<std::pair<std::string, world::Point>> BarOffsets(const std::vector<world::Point>& bars) {
  std::vector<std::pair<std::string, world::Point>> out;
  for (std::size_t i = 0; i < bars.size() && bars.size() > 1; ++i) {
    if (i != 1) out.emplace_back(BarName(i), bars[i] - bars[1]);
  }
  return out;
}

// MJCF: the elbow joint's armature (MuJoCo adds it to the joint's diagonal of M, as brachio adds
// Ia to m22); nothing when the model has none (the file is then as before).
std::string ArmatureAttribute(const model::Parameters& p) {
  return p.Ia > 0.0 ? fmt::format(" armature=\"{}\"", N(p.Ia)) : std::string();
}

// MJCF: the elbow's actuator. Without a lag a motor; with one (Td > 0) a first-order filter on
// the control (MuJoCo's dyntype "filter": act' = (ctrl − act)/Td, torque = K act), the drive's
// lag as brachio's runtime plant carries it.
std::string MjcfActuator(const model::Parameters& p, const std::string& ctrl) {
  if (!(p.Td > 0.0)) return fmt::format("<motor name=\"elbow\" joint=\"elbow\" gear=\"{}\" {}/>", N(p.K), ctrl);
  return fmt::format("<general name=\"elbow\" joint=\"elbow\" gear=\"{}\" dyntype=\"filter\" dynprm=\"{}\" {}/>",
                     N(p.K), N(p.Td), ctrl);
}

// URDF has no armature, no drive lag and no torque–speed line: what the file leaves out of the
// model, as comment lines ("" when the model has none of them).
std::string UrdfOmissions(const model::RobotModel& m) {
  const model::Parameters& p = m.parameters;
  std::string out;
  if (p.Ia > 0.0) {
    out += fmt::format("\n     URDF has no armature: the elbow drive's rotor inertia through its gear, Ia = {} kg*m^2\n"
                       "     (added to m22 in brachio), is not in this file.", N(p.Ia));
  }
  if (p.Td > 0.0) out += fmt::format("\n     Not in this file: the drive's torque lag Td = {} s.", N(p.Td));
  if (m.limits.no_load_speed > 0.0) {
    out += fmt::format("\n     Not in this file: the torque-speed line's no-load speed {} rad/s.", N(m.limits.no_load_speed));
  }
  return out;
}

}  // namespace

std::vector<world::Point> ExportBars(const world::Ladder& ladder) {
  return ladder.TaskBars(ladder.regular() ? 1 : ladder.rungs());
}

std::string ToMjcf(const model::RobotModel& m, const ExportOptions& o) {
  const model::Parameters& p = m.parameters;
  const double c1 = o.coulomb ? p.c1 : 0.0, c2 = o.coulomb ? p.c2 : 0.0;
  const auto inertia = [](double I) {
    const double other = std::max(I, kMinExportInertia);
    return fmt::format("{} {} {}", N(std::max(I, kMinExportInertia)), N(other), N(other));
  };
  std::string bars;
  for (const auto& [name, at] : BarOffsets(o.bars)) {
    bars += fmt::format("    <site name=\"{}\" pos=\"0 {} {}\" size=\"0.015\"/>\n", name, N(at.x), N(at.y));
  }
  return fmt::format(
      R"(<!-- {comment}
     Written by brachio {version} (brachio model export). The robot moves in the y-z plane; the
     joint positions are brachio's theta1 (pivot) and theta2 (elbow), rad; the control is the
     elbow voltage v_r, V (torque = K v_r: gear {K} N*m/V). Elbow speed limit {speed} rad/s (no
     MJCF equivalent). -->
<mujoco model="{name}">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{dt}" integrator="RK4" gravity="0 0 {gz}"/>
  <worldbody>
    <site name="bar_pivot" pos="0 0 0" size="0.015"/>
{bars}    <body name="link1" pos="0 0 0">
      <joint name="pivot" type="hinge" pos="0 0 0" axis="1 0 0" damping="{d1}" frictionloss="{c1}" limited="false"/>
      <inertial pos="0 {o1} {mlc1}" mass="{m1}" diaginertia="{I1}"/>
      <geom type="capsule" fromto="0 0 0 0 0 {ml1}" size="0.01" contype="0" conaffinity="0" mass="0"/>
      <body name="link2" pos="0 0 {ml1}">
        <joint name="elbow" type="hinge" pos="0 0 0" axis="1 0 0" damping="{d2}" frictionloss="{c2}"{armature} {range}/>
        <inertial pos="0 {o2} {mlc2}" mass="{m2}" diaginertia="{I2}"/>
        <geom type="capsule" fromto="0 0 0 0 0 {ml2}" size="0.01" contype="0" conaffinity="0" mass="0"/>
        <site name="gripper" pos="0 0 {ml2}" size="0.015"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    {actuator}
  </actuator>
</mujoco>
)",
      fmt::arg("comment", CommentText(m.name + (m.description.empty() ? "" : ": " + m.description))),
      fmt::arg("version", Version()), fmt::arg("name", XmlEscaped(m.name)), fmt::arg("dt", N(o.timestep)),
      fmt::arg("gz", N(-p.g)), fmt::arg("bars", bars), fmt::arg("d1", N(p.d1)), fmt::arg("c1", N(c1)),
      fmt::arg("d2", N(p.d2)), fmt::arg("c2", N(c2)), fmt::arg("m1", N(p.m1)), fmt::arg("m2", N(p.m2)),
      fmt::arg("mlc1", N(-p.lc1)), fmt::arg("o1", N(p.e1 + o.com_offset1)), fmt::arg("o2", N(p.e2 + o.com_offset2)),
      fmt::arg("mlc2", N(-p.lc2)), fmt::arg("ml1", N(-p.l1)), fmt::arg("ml2", N(-p.l2)), fmt::arg("armature", ArmatureAttribute(p)),
      fmt::arg("I1", inertia(p.I1)), fmt::arg("I2", inertia(p.I2)),
      fmt::arg("range", o.limits ? fmt::format("limited=\"true\" range=\"{} {}\"", N(-m.limits.theta2), N(m.limits.theta2))
                                 : std::string("limited=\"false\"")),
      fmt::arg("actuator", MjcfActuator(p, o.limits ? fmt::format("ctrllimited=\"true\" ctrlrange=\"{} {}\"",
                                                                 N(-m.limits.voltage), N(m.limits.voltage))
                                                   : std::string("ctrllimited=\"false\""))),
      fmt::arg("K", N(p.K)), fmt::arg("speed", N(m.limits.elbow_speed)));
}

std::string ToUrdf(const model::RobotModel& m, const ExportOptions& o) {
  const model::Parameters& p = m.parameters;
  const double c1 = o.coulomb ? p.c1 : 0.0, c2 = o.coulomb ? p.c2 : 0.0;
  const auto inertial = [](double mass, double lc, double e, double I) {
    const double other = std::max(I, kMinExportInertia);
    return fmt::format(
        "    <inertial>\n      <origin xyz=\"0 {} {}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n"
        "      <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/>\n    </inertial>\n",
        N(e), N(-lc), N(mass), N(I), N(other), N(other));
  };
  std::string bars;
  for (const auto& [name, at] : BarOffsets(o.bars)) {
    bars += fmt::format("  <link name=\"{0}\"/>\n  <joint name=\"{0}\" type=\"fixed\">\n    <parent link=\"bar\"/>\n"
                        "    <child link=\"{0}\"/>\n    <origin xyz=\"0 {1} {2}\" rpy=\"0 0 0\"/>\n  </joint>\n",
                        name, N(at.x), N(at.y));
  }
  return fmt::format(
      R"(<?xml version="1.0"?>
<!-- {comment}
     Written by brachio {version} (brachio model export). The robot moves in the y-z plane (the
     hinge axes are x); the joint positions are brachio's theta1 (pivot) and theta2 (elbow), rad.
     The elbow torque constant is K = {K} N*m/V: the effort limit is K times the voltage limit.
     Read back with: brachio model import FILE.urdf --pivot-link link1 --elbow-joint elbow
       --tip-frame gripper --torque-constant {K}{com_flag}{omissions} -->
<robot name="{name}">
  <link name="bar"/>
{bars}  <link name="link1">
{inertial1}  </link>
  <joint name="pivot" type="continuous">
    <parent link="bar"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="{d1}" friction="{c1}"/>
  </joint>
  <link name="link2">
{inertial2}  </link>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 {ml1}" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="{lo}" upper="{hi}" effort="{effort}" velocity="{speed}"/>
    <dynamics damping="{d2}" friction="{c2}"/>
  </joint>
  <link name="gripper"/>
  <joint name="gripper" type="fixed">
    <parent link="link2"/>
    <child link="gripper"/>
    <origin xyz="0 0 {ml2}" rpy="0 0 0"/>
  </joint>
</robot>
)",
      fmt::arg("comment", CommentText(m.name + (m.description.empty() ? "" : ": " + m.description))),
      fmt::arg("version", Version()), fmt::arg("name", XmlEscaped(m.name)), fmt::arg("bars", bars),
      fmt::arg("inertial1", inertial(p.m1, p.lc1, p.e1, p.I1)),
      fmt::arg("inertial2", inertial(p.m2, p.lc2, p.e2, p.I2)), fmt::arg("omissions", UrdfOmissions(m)),
      fmt::arg("com_flag", p.e1 != 0.0 || p.e2 != 0.0 ? " --model-com-offsets" : ""),
      fmt::arg("d1", N(p.d1)), fmt::arg("c1", N(c1)), fmt::arg("d2", N(p.d2)), fmt::arg("c2", N(c2)),
      fmt::arg("ml1", N(-p.l1)), fmt::arg("ml2", N(-p.l2)), fmt::arg("lo", N(-m.limits.theta2)),
      fmt::arg("hi", N(m.limits.theta2)), fmt::arg("effort", N(p.K * m.limits.voltage)),
      fmt::arg("speed", N(m.limits.elbow_speed)), fmt::arg("K", N(p.K)));
}

}  // namespace brachio::interop
