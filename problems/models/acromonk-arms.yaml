# This model is derived from ../shared/data/acromonk/acromonk.urdf, published under the licence below (../shared/data/acromonk/LICENSE).
#
# BSD 3-Clause License
#
# Copyright (c) 2022, underactuated-robotics / release_version
# All rights reserved.
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
# 1. Redistributions of source code must retain the above copyright notice, this
#    list of conditions and the following disclaimer.
#
# 2. Redistributions in binary form must reproduce the above copyright notice,
#    this list of conditions and the following disclaimer in the documentation
#    and/or other materials provided with the distribution.
#
# 3. Neither the name of the copyright holder nor the names of its
#    contributors may be used to endorse or promote products derived from
#    this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE
# DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE
# FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL
# DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR
# SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER
# CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY,
# OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE
# OF THIS SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
model: "acromonk-arms"
description: "acromonk imported from its URDF (pivot link hook_1, elbow joint joint_1, tip hook_2): masses, inertias and centres of mass of the planar two-link reduction"
provenance:
  "urdf": "../shared/data/acromonk/acromonk.urdf"
  "urdf_sha256": "ee6364dc13a02be1dbdfd30e1775093733b172eb961b635585a3aaa333139817"
  "robot": "acromonk"
  "pivot": "link hook_1, joint virtul_joint_hook_1"
  "elbow": "joint joint_1"
  "tip": "hook_2"
  "plane": "yz"
  "link1": "hook_1 (1.0419 kg)"
  "link2": "link_2 + IMU + hook_2 (0.631065 kg)"
  "angles": "theta1 = q(virtul_joint_hook_1) - 0.063610 rad; theta2 = q(joint_1) + 0.000000 rad"
  "com_offsets": "-0.005815 m (link 1), 0.008817 m (link 2) perpendicular to the link axes, not modelled: up to 0.1140 N*m of gravity torque (2.23 % of the largest)"
  "source l1": "joint virtul_joint_hook_1 to joint joint_1"
  "source l2": "joint joint_1 to hook_2 (equal to l1 but for 1.7e-16 m of rounding)"
  "source d1": "0: joint virtul_joint_hook_1 has no <dynamics damping>"
  "source d2": "0: joint joint_1 has no <dynamics damping>"
  "source c1": "0: joint virtul_joint_hook_1 has no <dynamics friction>"
  "source c2": "0: joint joint_1 has no <dynamics friction>"
  "source K": "1 N*m/V: a torque-controlled motor (the command is the torque in N*m)"
  "source g": "9.81 m/s^2 (project convention)"
  "source limits.voltage": "<limit effort> 16 N*m of joint joint_1 / K"
  "source limits.elbow_speed": "<limit velocity> of joint joint_1"
  "source limits.theta2": "<limit lower upper> of joint joint_1 (the smaller side)"
  "pivot_b": "held by hook_2: link 1 = link_2 + IMU + hook_2 (0.631065 kg) from hook_2 to joint joint_1; link 2 = hook_1 (1.0419 kg) from joint joint_1 to joint virtul_joint_hook_1's origin; d1, c1, d2, c2, K, g as for the first pivot"
  "pivot_b com_offsets": "-0.008817 m (link 1), 0.005815 m (link 2), not modelled"
  "pivot_b against Flipped(parameters)": "largest relative difference 4.4e-16 (lc1)"
  "note": "link world: declared (joints name it as their parent without declaring it)"
  "tool": "brachio 0.1.0"
  "command": "brachio model import ../shared/data/acromonk/acromonk.urdf --pivot-link hook_1 --elbow-joint joint_1 --tip-frame hook_2 --notice ../shared/data/acromonk/LICENSE --both-arms --name acromonk-arms -o problems/models/acromonk-arms.yaml"
parameters:
  m1: 1.0419 kg  # mass of link 1 (pivot side, with the elbow motors)
  m2: 0.631065 kg  # mass of link 2
  I1: 0.0017085 kg*m^2  # inertia of link 1 about its centre of mass
  I2: 0.004120751149597156 kg*m^2  # inertia of link 2 about its centre of mass
  l1: 0.314646277746933 m  # length of link 1 (pivot to elbow)
  l2: 0.314646277746933 m  # length of link 2 (elbow to free gripper)
  lc1: 0.23431344946434446 m  # pivot to centre of mass of link 1
  lc2: 0.12446752816702414 m  # elbow to centre of mass of link 2
  d1: 0 N*m*s/rad  # viscous friction at the pivot
  d2: 0 N*m*s/rad  # viscous friction at the elbow
  c1: 0 N*m  # Coulomb friction at the pivot
  c2: 0 N*m  # Coulomb friction at the elbow
  K: 1 N*m/V  # elbow torque constant (tau = K v_r)
  g: 9.81 m/s^2  # gravitational acceleration
pivot_b:  # the two-link parameters with arm B on the pivot, for arms that differ (absent: the same as parameters)
  m1: 0.631065 kg  # mass of link 1 (pivot side, with the elbow motors)
  m2: 1.0419 kg  # mass of link 2
  I1: 0.004120751149597156 kg*m^2  # inertia of link 1 about its centre of mass
  I2: 0.0017085 kg*m^2  # inertia of link 2 about its centre of mass
  l1: 0.314646277746933 m  # length of link 1 (pivot to elbow)
  l2: 0.314646277746933 m  # length of link 2 (elbow to free gripper)
  lc1: 0.19017874957990893 m  # pivot to centre of mass of link 1
  lc2: 0.0803328282825885 m  # elbow to centre of mass of link 2
  d1: 0 N*m*s/rad  # viscous friction at the pivot
  d2: 0 N*m*s/rad  # viscous friction at the elbow
  c1: 0 N*m  # Coulomb friction at the pivot
  c2: 0 N*m  # Coulomb friction at the elbow
  K: 1 N*m/V  # elbow torque constant (tau = K v_r)
  g: 9.81 m/s^2  # gravitational acceleration
limits:
  voltage: 16 V  # largest |v_r| the motor driver accepts
  elbow_speed: 43 rad/s  # largest |theta2_dot| of the elbow drive
  theta2: 3.1415926 rad  # largest |theta2| before the mechanical stop
