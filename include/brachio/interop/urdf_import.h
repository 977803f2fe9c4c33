#pragma once
/// @file URDF import: a planar two-link chain of a URDF robot reduced to a brachio model.
///
/// The chain runs from the pivot link L (the arm holding the bar; its parent joint is the pivot,
/// joint 1) through the elbow joint J to the tip (the free hook or gripper: a frame, or a point
/// in the elbow's child link). Both joints must be revolute (or continuous), with parallel axes:
/// their common axis n is the normal of the plane the robot moves in. Everything else is folded:
///  - links attached by fixed joints are merged into the moving link they hang from: masses
///    add, the centre of mass is the mass-weighted mean, and the inertia tensors are moved to the
///    combined centre of mass by the parallel-axis theorem, I = Σ R_k I_k R_kᵀ + m_k (|d_k|² E − d_k d_kᵀ);
///  - the link's inertia in brachio is nᵀ I n, about the axis normal to the plane through the
///    combined centre of mass;
///  - l1 is the in-plane distance from the pivot joint to the elbow joint, l2 from the elbow to
///    the tip (offsets along n do not enter planar dynamics);
///  - each centre of mass is projected onto its link's axis (pivot→elbow, elbow→tip): lc is the
///    component along it; the perpendicular component is the model's e1, e2 with
///    model_com_offsets, and otherwise left out and reported with the gravity torque it leaves
///    out. It cannot be folded into an angle offset exactly:
///    brachio ties the centre of mass and the gripper of a link to one axis, and a rotation that
///    puts the centre of mass on it moves the gripper off it.
///  - the angles: θ1 = q1 + θ1_offset, θ2 = s·q2 + θ2_offset, with q the URDF joint positions,
///    s = ±1 the elbow axis against the pivot's, θ1_offset the angle of the pivot→elbow line from
///    the downward vertical at q = 0 (gravity is −z of the URDF's root frame), θ2_offset that of
///    the elbow→tip line from the pivot→elbow line at q2 = 0.
/// Friction and limits come from the URDF's `<dynamics damping friction>` and `<limit effort
/// velocity lower upper>` of the two joints, then from the options, then from a base model;
/// a value none of them gives is 0 (friction), 1 N·m/V (K: a torque-controlled motor), or an
/// error (limits). The ancestors of the pivot link (the ladder, the world) are not part of the
/// robot and are ignored.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "brachio/model/parameters.h"

namespace brachio::interop {

/// The plane the robot moves in, named by the URDF root frame's axes it spans; kAuto takes the
/// pivot joint's axis as its normal.
enum class Plane { kAuto, kYZ, kXZ, kXY };

struct UrdfImportOptions {
  std::string pivot_link;   ///< the link holding the bar; its parent joint is the pivot
  std::string elbow_joint;  ///< the actuated elbow joint
  std::optional<std::string> tip_frame;      ///< a link whose origin is the free gripper
  std::optional<Eigen::Vector3d> tip_point;  ///< or the gripper in the elbow child link's frame, m
  Plane plane = Plane::kAuto;
  /// Values the URDF lacks (it has no torque constant; friction is often missing). A value the
  /// URDF has is taken from it unless given here, in which case this one wins.
  std::optional<double> d1, d2, c1, c2, K;
  std::optional<model::RobotModel> base;  ///< fills what neither the URDF nor the above give
  /// Model the centres of mass off the link axes (Parameters::e1, e2) instead of leaving them
  /// out and reporting them; off by default (the reduction onto the axes, as before).
  bool model_com_offsets = false;
  /// Also reduce the robot held by its other arm's gripper (the tip) into the model's pivot_b:
  /// link 1 is then link 2's body from the tip to the elbow, link 2 link 1's body from the elbow
  /// to the pivot joint's origin (the first arm's gripper), in the same plane and sense.
  bool both_arms = false;
  std::string name;                       ///< the model's name (default: the URDF robot's name)
  std::string command_line;               ///< recorded in the provenance
};

/// One moving link of the reduced chain.
struct ReducedLink {
  std::vector<std::string> links;  ///< the URDF links merged into it (the moving one first)
  double mass = 0.0;               ///< kg
  double length = 0.0;             ///< joint to joint (or elbow to tip), in the plane, m
  double lc = 0.0;                 ///< centre of mass along the link axis from its joint, m
  double com_offset = 0.0;         ///< centre of mass perpendicular to the axis, CCW side positive, m
  double com_normal = 0.0;         ///< centre of mass along the plane normal, m (does not enter)
  double inertia = 0.0;            ///< about the plane normal through the centre of mass, kg·m²
};

struct UrdfImport {
  model::RobotModel model;
  std::string urdf_path;
  std::string urdf_sha256;
  std::string robot_name;
  std::string pivot_joint;  ///< the pivot link's parent joint
  std::string tip;          ///< the tip frame's name or "point x,y,z"
  std::string plane;        ///< "yz", "xz", "xy" or "normal (a, b, c)"
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  ///< plane normal in the root frame
  double theta1_offset = 0.0;  ///< θ1 = q1 + θ1_offset, rad
  double theta2_offset = 0.0;  ///< θ2 = s q2 + θ2_offset, rad
  double theta2_sign = 1.0;    ///< s
  ReducedLink link1, link2;
  /// With both_arms: the links of the robot held by its other arm (pivot_b), and how far its
  /// parameters are from model::Flipped(parameters): the largest relative difference over the
  /// fields (0 when both agree to rounding) and the field it is in.
  ReducedLink pivot_b_link1, pivot_b_link2;
  double flipped_difference = 0.0;
  std::string flipped_difference_field;
  /// The largest gravity torque the centre-of-mass offsets leave out, g (m1 |o1| + m2 |o2|), N·m
  /// (0 with model_com_offsets), and as a fraction of the largest gravity torque about the
  /// pivot, g (m1 lc1 + m2 (l1 + lc2)).
  double offset_gravity_torque = 0.0;
  double offset_gravity_fraction = 0.0;
  /// The coupling term m2 l1 lc2 cos θ2 of M and B becomes m2 l1 |c2| cos(θ2 + β2) with
  /// tan β2 = o2/lc2: its largest relative error, |c2|·max|cos(θ2+β2) − (lc2/|c2|) cos θ2|/lc2.
  double offset_coupling_fraction = 0.0;
  /// Where each parameter and limit came from: ("d1", "urdf <dynamics damping> of joint x"), ...
  std::vector<std::pair<std::string, std::string>> sources;
  std::vector<std::string> ignored;  ///< links not in the robot (ancestors of the pivot link)
};

/// Imports the URDF file at `path`. Bad input (malformed XML, a URDF urdfdom refuses, a link or
/// joint that is not there, a chain that is not a planar two-revolute-joint chain, a model that
/// does not validate) throws InputError naming the file (or the flag) and the element.
UrdfImport ImportUrdf(const std::string& path, const UrdfImportOptions& options);

/// The same from URDF text; `source` names it in errors and in the provenance.
UrdfImport ImportUrdfText(std::string_view text, const std::string& source, const UrdfImportOptions& options);

/// Parses "auto", "yz", "xz", "xy"; throws InputError(flag) otherwise.
Plane ParsePlane(const std::string& text, const std::string& flag);

}  // namespace brachio::interop
