# Column map for the AcroMonk recordings (../shared/data/acromonk/*.csv, BSD 3-Clause, LICENSE
# beside the data). The columns below read the rows while hook_1 holds the bar (arm A): all of
# ZB_pd_1x.csv, and swings 1, 3 and 5 of BF_pd_5x.csv. While hook_2 holds (BF swings 2 and 4,
# the `windows` at the end) the pivot link is AcroMonk's other link (0.63 kg, not the 1.04 kg
# link with the motor): the same robot held by its other arm (arm B), which brachio models as
# model::Flipped of arm A's parameters, with theta2 = -elbow_meas_pos (and its rate and the
# elbow torque negated: the motor keeps its own sign), theta1 as the map reads it.
#
# brachio: theta = sign * (column * unit) + offset (docs/conventions.md: theta1 of link 1 from
# the downward vertical, theta2 of link 2 relative to link 1, both counter-clockwise positive).
#
# Evidence, measured on the files (not assumed):
# - raw_imu_pos = shoulder_meas_pos + elbow_meas_pos while hook_1 holds (the IMU sits on link_2):
#   the lab's two angles turn the same way, so their signs relative to brachio are equal.
# - The URDF turns both joints about +x; viewed from +x (brachio x = URDF y) both are
#   counter-clockwise positive: sign +1 for both (-1 for both is the mirror view, equally valid,
#   but then every offset below flips). The ten two-bar rest poses of BF_pd_5x.csv put the free
#   hook on a bar 0.333-0.350 m away with these signs (the opposite elbow sign puts it 0.30 m
#   below the bar): sign(theta1) = sign(theta2) in the two-bar pose, as the geometry needs.
# - Offset of theta1: the link axis (hook to elbow, 0.314646 m) is 0.063606 rad from the hook_1
#   frame's axis (the URDF elbow sits 0.02 m off it); problems/models/acromonk.yaml found the
#   same (theta1 = q(virtul_joint_hook_1) - 0.063610 rad). The lab's shoulder is the URDF joint
#   angle: hanging at rest (ZB_pd_1x.csv, t < 0.03 s) it reads 0.0464 rad where the URDF's mass
#   distribution puts the rest at q = 0.0646 rad (0.018 rad apart); read as the link-axis angle
#   it would be 0.045 rad off. The shoulder is estimated from an IMU and drifts: in BF_pd_5x.csv
#   the two-bar poses, whose geometry fixes theta1 = +-0.5708 rad, give offsets from -0.032 rad
#   (at the start) to +0.065 rad (after 11 s). Treat theta1 as good to about +-0.05 rad.
# - Offset of theta2: 0. Both links' hooks sit the same 0.02 m off their frames, so the link axes
#   make the URDF joint angle; hanging at rest the encoder reads 0.0000 rad.
# - Input: elbow_meas_tau (N*m). elbow_cmd_tau and elbow_clipped_tau are 0 throughout the free
#   swings (they hold only the feed-forward: +-2.5 N*m at release, +-0.8 N*m while both hooks
#   hold; clipped equals cmd on every row of both files): the torque is the motor driver's own PD,
#   elbow_meas_tau = 15.5 N*m/rad (des - pos) + 0.13..0.17 N*m*s/rad (des_vel - vel) to within
#   0.11 N*m RMS of 0.52-0.69 N*m. A regression of elbow_meas_tau on the accelerations through
#   the URDF model correlates positively (0.69) with this sign and negatively with the other.
#
# Free-swing windows (one hook holding, the other free), chosen from the data:
#   ZB_pd_1x.csv@0.1025:3.6895
#     start: the IMU reading (raw_imu_pos) is frozen at 0.0465 rad for the first 11 rows while
#     the elbow moves and the torque is already non-zero, so the shoulder there is not measured;
#     end: at t = 3.6957 s the shoulder rate jumps from -1.87 to -3.68 rad/s and back (the hook
#     strikes the bar); the last sample before it is 3.68945 s (the window ends are rounded outwards to 0.1 ms).
#   BF_pd_5x.csv@0.2455:2.0688,4.7257:6.5460,9.3778:11.1118   (this map: hook_1 holds)
#   BF_pd_5x.csv@2.4295:4.3086,7.1246:8.8138                  (hook_2 holds: the windows below)
#     state_machine_flag: 0 = release (both hooks on bars, feed-forward +-2.5 N*m), 1 = swing
#     (1.944 s of trajectory tracking each time), 2 = catch (both hooks on bars, +-0.8 N*m).
#     Flags 0 and 2 are excluded: the passive joint's equation of motion with the URDF model
#     leaves about -3 N*m there (the bar's constraint). Each window starts where that residual
#     (sliding RMS over 17 samples) stays below 1 N*m for 25 samples after the flag turns 1 (the
#     release transient), and ends before the first rate jump or residual burst of the catch.
#     After each swing the lab's shoulder moves to the new holding hook: it jumps at the
#     2 -> 0 flag change (e.g. 0.5653 -> -0.5493 rad at t = 2.287 s, = theta1 + theta2 - pi of
#     the caught pose), while elbow_meas_pos keeps the motor's sign, so brachio's theta2 is
#     -elbow_meas_pos while hook_2 holds (the ten two-bar poses confirm it; the planned
#     elbow_des_pos_store also flips sign between swings while the shoulder's does not).
#     The same jump fixes theta1 while hook_2 holds: at t = 2.25 s (hook_1, caught) brachio's
#     theta1 + theta2 + pi is 0.5668 - 0.0636 + 2.0254 + pi = -0.6131 rad (wrapped), and at
#     t = 2.30 s (hook_2) shoulder_meas_pos - 0.0636 = -0.6135 rad: the map's own offset; theta2
#     2.0254 then -(2.0185) rad. So arm B needs only the elbow's signs.
columns:
  time: {column: meas_time, unit: s}
  theta1: {column: shoulder_meas_pos, unit: rad, sign: 1, offset: -0.063606 rad}
  theta2: {column: elbow_meas_pos, unit: rad, sign: 1, offset: 0 rad}
  theta1_dot: {column: shoulder_meas_vel, unit: rad/s, sign: 1}
  theta2_dot: {column: elbow_meas_vel, unit: rad/s, sign: 1}
  input: {column: elbow_meas_tau, unit: N*m, sign: 1}
nan: skip
# While hook_2 holds (arm B): from the 2 -> 0 flag change at which the shoulder jumps to the new
# holding hook (t = 2.2870, 6.7645 s) to the next (4.5164, 9.0218 s), the window ends between rows.
windows:
  - {log: BF_pd_5x.csv, from: 2.2850 s, to: 4.5140 s, arm: B, theta2: {sign: -1}, theta2_dot: {sign: -1}, input: {sign: -1}}
  - {log: BF_pd_5x.csv, from: 6.7620 s, to: 9.0195 s, arm: B, theta2: {sign: -1}, theta2_dot: {sign: -1}, input: {sign: -1}}
