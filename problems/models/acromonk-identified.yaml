# This model is identified from ../shared/data/acromonk/ZB_pd_1x.csv and BF_pd_5x.csv (scripts/identify-acromonk),
# recorded and published under the licence below (../shared/data/acromonk/LICENSE).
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
model: "acromonk-identified"
description: "acromonk identified from 6 log window(s) (brachio identify)"
provenance:
  "base_model": "problems/models/acromonk.yaml"
  "log 1": "../shared/data/acromonk/ZB_pd_1x.csv@0.1025:3.6895"
  "log 1 sha256": "bf425798f5b26054fc12eba823a7b4738e76db62360dabaab900edad5e706dc5"
  "log 2": "../shared/data/acromonk/BF_pd_5x.csv@0.2455:2.0688"
  "log 2 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "log 3": "../shared/data/acromonk/BF_pd_5x.csv@2.4295:4.3086"
  "log 3 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "log 4": "../shared/data/acromonk/BF_pd_5x.csv@4.7257:6.546"
  "log 4 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "log 5": "../shared/data/acromonk/BF_pd_5x.csv@7.1246:8.8138"
  "log 5 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "log 6": "../shared/data/acromonk/BF_pd_5x.csv@9.3778:11.1118"
  "log 6 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "columns": "problems/acromonk-columns.yaml"
  "fitted": "I1,I2,d1,d2,c1,c2,Ia,e2"
  "fit I1": "undetermined (not determined by the logs; kept along the undetermined direction, base 0.0017085)"
  "fit I2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0.00412075)"
  "fit d1": "undetermined (not determined by the logs; kept along the undetermined direction, base 0); at bound: d1 = 0 N*m*s/rad is on its lower bound 0 N*m*s/rad (friction cannot be negative)"
  "fit d2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "fit c1": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "fit c2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "fit Ia": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "fit e2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "undetermined 1": "-0.56 I1 - 0.18 I2 + 0.40 d2 + 0.16 c2 + 0.62 Ia - 0.28 e2 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 2": "0.75 d1 + 0.66 c1 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 3": "-0.40 d2 + 0.92 c2 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 4": "-0.66 d1 + 0.75 c1 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "status": "at bound"
  "tool": "brachio 0.1.0"
  "command": "brachio identify ../shared/data/acromonk/ZB_pd_1x.csv@0.1025:3.6895 ../shared/data/acromonk/BF_pd_5x.csv@0.2455:2.0688,2.4295:4.3086,4.7257:6.5460,7.1246:8.8138,9.3778:11.1118 --columns problems/acromonk-columns.yaml --model acromonk --input torque --fit I1,I2,d1,d2,c1,c2,Ia,e2 --window 0.15 -o problems/models/acromonk-identified.yaml --report /tmp/acroreport"
parameters:
  m1: 1.0419 kg  # mass of link 1 (pivot side, with the elbow motors)
  m2: 0.631065 kg  # mass of link 2
  I1: 0.013572636374635828 kg*m^2  # inertia of link 1 about its centre of mass
  I2: 0.009462776346807382 kg*m^2  # inertia of link 2 about its centre of mass
  l1: 0.314646277746933 m  # length of link 1 (pivot to elbow)
  l2: 0.314646277746933 m  # length of link 2 (elbow to free gripper)
  lc1: 0.23431344946434446 m  # pivot to centre of mass of link 1
  lc2: 0.12446752816702414 m  # elbow to centre of mass of link 2
  d1: 0 N*m*s/rad  # viscous friction at the pivot
  d2: 0.03240128553008996 N*m*s/rad  # viscous friction at the elbow
  c1: 4.5087440862451536e-05 N*m  # Coulomb friction at the pivot
  c2: 0.028504848603200777 N*m  # Coulomb friction at the elbow
  K: 1 N*m/V  # elbow torque constant (tau = K v_r)
  g: 9.81 m/s^2  # gravitational acceleration
  Ia: 0.002902283348612907 kg*m^2  # armature: rotor inertia reflected through the gear (I_m n^2), on the elbow
  e2: 0.0041268185623544815 m  # centre of mass of link 2 off its axis (counter-clockwise side)
pivot_b:  # the two-link parameters with arm B on the pivot, for arms that differ (absent: the same as parameters)
  m1: 0.631065 kg  # mass of link 1 (pivot side, with the elbow motors)
  m2: 1.0419 kg  # mass of link 2
  I1: 0.009462776346807382 kg*m^2  # inertia of link 1 about its centre of mass
  I2: 0.013572636374635828 kg*m^2  # inertia of link 2 about its centre of mass
  l1: 0.314646277746933 m  # length of link 1 (pivot to elbow)
  l2: 0.314646277746933 m  # length of link 2 (elbow to free gripper)
  lc1: 0.19017874957990885 m  # pivot to centre of mass of link 1
  lc2: 0.08033282828258853 m  # elbow to centre of mass of link 2
  d1: 0 N*m*s/rad  # viscous friction at the pivot
  d2: 0.03240128553008996 N*m*s/rad  # viscous friction at the elbow
  c1: 4.5087440862451536e-05 N*m  # Coulomb friction at the pivot
  c2: 0.028504848603200777 N*m  # Coulomb friction at the elbow
  K: 1 N*m/V  # elbow torque constant (tau = K v_r)
  g: 9.81 m/s^2  # gravitational acceleration
  Ia: 0.002902283348612907 kg*m^2  # armature: rotor inertia reflected through the gear (I_m n^2), on the elbow
  e1: -0.0041268185623544815 m  # centre of mass of link 1 off its axis (counter-clockwise side)
limits:
  voltage: 16 V  # largest |v_r| the motor driver accepts
  elbow_speed: 43 rad/s  # largest |theta2_dot| of the elbow drive
  theta2: 3.1415926 rad  # largest |theta2| before the mechanical stop
