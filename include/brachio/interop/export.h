#pragma once
/// @file A brachio model for other tools: MuJoCo's MJCF and URDF.
///
/// Both put the robot in the y–z plane of their world frame (x is the hinge axis, z up, gravity
/// −z), brachio's (x, y) being the world's (y, z): a positive rotation about +x is brachio's
/// counter-clockwise, and the joint positions are θ1 and θ2 themselves. Link 1 hangs from the
/// pivot bar at the origin along −z (its frame's −z is the pivot→elbow axis), link 2 from the
/// elbow; each link's centre of mass is at lc along its axis and e off it (Parameters::e1, e2,
/// counter-clockwise side: +y at rest), its inertia about x is I (about the
/// other axes, which a planar motion never exercises, the same value), each at least 1e-14 kg·m² (MuJoCo
/// refuses a moving body with less than its mjMINVAL = 1e-15). Bars are sites (MJCF) or fixed
/// links (URDF) at (0, x, y), their world points (world/ladder.h) less the pivot bar's, bar 1,
/// the robot hanging from it as it does from the ceiling: bar 0 is `bar_behind`, bar 1 the pivot
/// (the MJCF site `bar_pivot`, the URDF root link `bar`), bar 2 `bar_ahead`, bar k > 2 `bar_k`.
///
/// MJCF: hinge joints with `damping` (d_i) and `frictionloss` (c_i), the elbow with its range
/// ±θ2 limit and its `armature` Ia (when the model has one), a `motor` on the elbow with gear K
/// and ctrlrange ±voltage limit (the control is v_r in V; with a drive lag Td > 0 a `general`
/// actuator with dyntype `filter`, dynprm Td: the first-order torque lag), a site `gripper` at
/// the free end, RK4 at the given step.
/// URDF: a root link `bar`, a continuous joint `pivot` to `link1`, a revolute `elbow` to `link2`
/// with `<limit effort = K·v_max, velocity, lower/upper = ∓θ2 limit>` and `<dynamics damping
/// friction>`, a fixed joint to a massless link `gripper`; `brachio model import` reads it back
/// with `--pivot-link link1 --elbow-joint elbow --tip-frame gripper --torque-constant K` (and
/// `--model-com-offsets` for e1, e2). URDF has no armature, drive lag or torque–speed line: the
/// file's opening comment names those the model has.

#include <string>
#include <vector>

#include "brachio/model/parameters.h"
#include "brachio/world/ladder.h"

namespace brachio::interop {

struct ExportOptions {
  /// The bars as world points, m (ExportBars of a ladder); empty: the pivot bar only. With
  /// bars, bars[1] is the pivot bar, at the model's origin.
  std::vector<world::Point> bars;
  double timestep = 1e-4;             ///< MJCF: the integrator's fixed step, s
  bool coulomb = true;                ///< false: Coulomb friction left out (frictionloss 0)
  /// false: no elbow stop and no clamp on the control (the cross-check: brachio's simulator
  /// stops at the stop and records, not clamps, the voltage).
  bool limits = true;
  /// MJCF: each link's centre of mass this far further off its axis than the model's e_i,
  /// counter-clockwise side positive, m (the cross-check's --com-offsets measures what leaving
  /// an offset out of brachio's model costs).
  double com_offset1 = 0.0, com_offset2 = 0.0;
};

/// The bars an export shows of `ladder`: a regular ladder's bars 0, 1 and 2 (the two-bar start
/// and the first rung's target), every bar of a listed one.
std::vector<world::Point> ExportBars(const world::Ladder& ladder);

/// The smallest inertia written about any axis, kg·m² (MuJoCo refuses a moving body without).
inline constexpr double kMinExportInertia = 1e-14;

std::string ToMjcf(const model::RobotModel& model, const ExportOptions& options);
std::string ToUrdf(const model::RobotModel& model, const ExportOptions& options);

}  // namespace brachio::interop
