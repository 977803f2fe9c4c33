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
description: "acromonk identified from 4 log window(s) (brachio identify)"
provenance:
  "base_model": "problems/models/acromonk.yaml"
  "log 1": "../shared/data/acromonk/ZB_pd_1x.csv@0.1025:3.6895"
  "log 1 sha256": "bf425798f5b26054fc12eba823a7b4738e76db62360dabaab900edad5e706dc5"
  "log 2": "../shared/data/acromonk/BF_pd_5x.csv@0.2455:2.0688"
  "log 2 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "log 3": "../shared/data/acromonk/BF_pd_5x.csv@4.7257:6.546"
  "log 3 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "log 4": "../shared/data/acromonk/BF_pd_5x.csv@9.3778:11.1118"
  "log 4 sha256": "fd12b5c23be7d226d0ae32cffc08a9c47bf647437002dfc7603c38775081a059"
  "columns": "problems/acromonk-columns.yaml"
  "fitted": "m2,I1,I2,lc2,d1,d2,c1,c2"
  "fit m2": "0.371144 +/- 0.056 (base 0.631065)"
  "fit I1": "undetermined (not determined by the logs; kept along the undetermined direction, base 0.0017085)"
  "fit I2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0.00412075); implausible: I2 = 0.006277 kg*m^2 exceeds m2*lc2*(l2 - lc2) = 0.003946 kg*m^2, the most a link whose mass lies on its axis between its joint and its end can have"
  "fit lc2": "0.276145 +/- 0.043 (base 0.124468)"
  "fit d1": "undetermined (not determined by the logs; kept along the undetermined direction, base 0); at bound: d1 = 0 N*m*s/rad is on its lower bound 0 N*m*s/rad (friction cannot be negative)"
  "fit d2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "fit c1": "undetermined (not determined by the logs; kept along the undetermined direction, base 0); at bound: c1 = 0 N*m is on its lower bound 0 N*m (friction cannot be negative)"
  "fit c2": "undetermined (not determined by the logs; kept along the undetermined direction, base 0)"
  "undetermined 1": "0.91 d2 + 0.40 c2 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 2": "0.98 I1 - 0.15 I2 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 3": "0.73 d1 + 0.67 c1 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 4": "-0.40 d2 + 0.92 c2 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "undetermined 5": "-0.68 d1 + 0.73 c1 (relative changes): a combination these logs do not determine (its standard deviation would exceed the parameters' size); kept at the base model's values along it"
  "status": "at bound"
  "tool": "brachio 0.1.0"
  "command": "brachio identify ../shared/data/acromonk/ZB_pd_1x.csv@0.1025:3.6895 ../shared/data/acromonk/BF_pd_5x.csv@0.2455:2.0688,4.7257:6.5460,9.3778:11.1118 --columns problems/acromonk-columns.yaml --model acromonk --input torque --fit m2,lc2,I1,I2,d1,d2,c1,c2 --window 0.15 -o problems/models/acromonk-identified.yaml"
parameters:
  m1: 1.0419 kg  # mass of link 1 (pivot side, with the elbow motors)
  m2: 0.3711442850192799 kg  # mass of link 2
  I1: 0.0016758902313126784 kg*m^2  # inertia of link 1 about its centre of mass
  I2: 0.006276586545779768 kg*m^2  # inertia of link 2 about its centre of mass
  l1: 0.314646277746933 m  # length of link 1 (pivot to elbow)
  l2: 0.314646277746933 m  # length of link 2 (elbow to free gripper)
  lc1: 0.23431344946434446 m  # pivot to centre of mass of link 1
  lc2: 0.2761450828193571 m  # elbow to centre of mass of link 2
  d1: 0 N*m*s/rad  # viscous friction at the pivot
  d2: 4.600460009406087e-05 N*m*s/rad  # viscous friction at the elbow
  c1: 0 N*m  # Coulomb friction at the pivot
  c2: 3.848265009536534e-05 N*m  # Coulomb friction at the elbow
  K: 1 N*m/V  # elbow torque constant (tau = K v_r)
  g: 9.81 m/s^2  # gravitational acceleration
limits:
  voltage: 16 V  # largest |v_r| the motor driver accepts
  elbow_speed: 43 rad/s  # largest |theta2_dot| of the elbow drive
  theta2: 3.1415926 rad  # largest |theta2| before the mechanical stop
