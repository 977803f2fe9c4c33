#pragma once
// Internal to the library: the URDF import's pure stages, free of urdfdom so that tests reach
// them with geometry of their own (src/interop/urdf_import.cc is the only file that parses URDF).
//
// ImportUrdfText runs: parse and find the chain; merge fixed links into their moving link
// (MergeFixedLinks); detect the plane of motion (DetectPlaneOfMotion); reduce each link to the
// two-link parameters (ReduceLink1, ReduceLink2); the angle offsets (ComputeAngleOffsets); then
// friction, limits and provenance.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "brachio/interop/urdf_import.h"

namespace brachio::interop::internal {

/// A rigid transform: p_parent = R p_child + t (m).
struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Frame operator*(const Frame& o) const { return {R * o.R, R * o.t + t}; }
  Frame Inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
};

/// One URDF link as MergeFixedLinks takes it: where it is and its `<inertial>`, if any.
struct LinkInertial {
  std::string link;                 ///< the link's name
  Frame frame;                      ///< the link's frame in the root frame at q = 0
  bool has_inertial = false;        ///< false: the link adds its name and no mass
  double mass = 0.0;                ///< kg
  Frame origin;                     ///< the `<inertial><origin>` in the link's frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the centre of mass, in `origin`'s axes, kg·m²
};

/// A link and the links fixed to it, with their mass properties in the link's frame.
struct Body {
  std::vector<std::string> links;  ///< the moving link first, then those fixed to it
  double mass = 0.0;               ///< kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();        ///< centre of mass in the body frame, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();    ///< about com, in the body frame's axes, kg·m²
};

/// Merges `links` (the moving link first) into one body in `body_frame` (the moving link's frame
/// in the root frame): masses add, the centre of mass is the mass-weighted mean, and each inertia
/// tensor is rotated into the body's axes and moved to the combined centre of mass by the
/// parallel-axis theorem, I = Σ R_k I_k R_kᵀ + m_k (|d_k|² E − d_k d_kᵀ). A massless body has its
/// centre of mass at the body frame's origin.
Body MergeFixedLinks(const std::vector<LinkInertial>& links, const Frame& body_frame);

/// The two hinges whose common axis is the plane normal.
struct HingeAxes {
  std::string pivot_joint, elbow_joint;  ///< names, for messages
  Eigen::Vector3d pivot_axis = Eigen::Vector3d::UnitX();  ///< `<axis xyz>` in link 1's frame
  Eigen::Vector3d elbow_axis = Eigen::Vector3d::UnitX();  ///< `<axis xyz>` in link 2's frame
};

/// The vertical plane the chain moves in, in link 1's frame at q = 0.
struct PlaneOfMotion {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();       ///< the pivot's unit axis n, link 1's frame
  Eigen::Vector3d normal_root = Eigen::Vector3d::UnitX();  ///< n in the root frame
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();           ///< against gravity, in the plane, link 1's frame
  Eigen::Vector3d right = Eigen::Vector3d::UnitY();        ///< up × n: (right, up, n) is right-handed
  double theta2_sign = 1.0;  ///< +1: the elbow's axis is along the pivot's, −1: against it
  std::string name;          ///< "yz", "xz", "xy" or "normal (a, b, c)" (of normal_root)
  /// `v` (link 1's frame) in the plane's coordinates (right, up), m.
  Eigen::Vector2d Planar(const Eigen::Vector3d& v) const { return Eigen::Vector2d(v.dot(right), v.dot(up)); }
};

/// The plane normal to the pivot's axis, given link 1's frame in the root frame and link 2's in
/// link 1's at q = 0; gravity is −z of the root frame. Throws InputError(source, joint) for a
/// zero axis, an axis not normal to `requested` (unless kAuto), an elbow axis not parallel to the
/// pivot's (1e-4), or a plane tilted more than 1e-4 rad from the vertical.
PlaneOfMotion DetectPlaneOfMotion(const HingeAxes& axes, const Frame& link1, const Frame& link2_in_1, Plane requested,
                                  const std::string& source);

/// Link 1 reduced: from the pivot (the origin of its frame) to the elbow at `link2_in_1.t`.
/// Throws InputError(source, "joint <elbow_joint>") when the elbow lies on the pivot's axis.
ReducedLink ReduceLink1(const Body& body1, const Frame& link2_in_1, const PlaneOfMotion& plane,
                        const std::string& elbow_joint, const std::string& source);

/// Link 2 reduced: from the elbow to `tip_in_2` (link 2's frame, m), in link 1's frame at q2 = 0.
/// Throws InputError(tip_flag) naming `tip` when the tip lies on the elbow's axis.
ReducedLink ReduceLink2(const Body& body2, const Frame& link2_in_1, const Eigen::Vector3d& tip_in_2,
                        const PlaneOfMotion& plane, const std::string& tip, const std::string& tip_flag);

/// The robot held by its other arm: its link 1 is `body2` (reduced as link 2) from the tip
/// `tip_in_2` to the elbow, its link 2 is `body1` (reduced as link 1) from the elbow to link 1's
/// pivot (the origin of its frame), with the same plane normal (the counter-clockwise side is the
/// same). Mass, inertia and the links merged are the bodies'; length, lc and the offset are
/// measured along the new axes.
void ReduceOtherPivot(const Body& body1, const Body& body2, const ReducedLink& link1, const ReducedLink& link2,
                      const Frame& link2_in_1, const Eigen::Vector3d& tip_in_2, const PlaneOfMotion& plane,
                      ReducedLink& other1, ReducedLink& other2);

/// θ1 = q1 + theta1, θ2 = s q2 + theta2 (rad).
struct AngleOffsets {
  double theta1 = 0.0;  ///< the pivot→elbow line from the downward vertical at q = 0, rad
  double theta2 = 0.0;  ///< the elbow→tip line from the pivot→elbow line at q2 = 0, in (−π, π], rad
};

/// The angle offsets of the chain whose elbow is at `link2_in_1.t` and tip at `tip_in_2`.
AngleOffsets ComputeAngleOffsets(const Frame& link2_in_1, const Eigen::Vector3d& tip_in_2, const PlaneOfMotion& plane);

}  // namespace brachio::interop::internal
