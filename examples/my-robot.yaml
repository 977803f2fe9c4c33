# The robot of examples/identify-and-redesign.sh: Table 1 of the paper (problems/models/table1.yaml)
# with two terms the book's model does not have, an armature Ia and an offset e2 (docs/model.md).
model: "my-robot"
description: "Table 1 of the paper with an armature (Ia) and link 2's centre of mass 3 cm off its axis (e2): the robot of examples/identify-and-redesign.sh"
parameters:
  m1: 3.499 kg
  m2: 1.232 kg
  I1: 0.090 kg*m^2
  I2: 0.033 kg*m^2
  l1: 0.50 m
  l2: 0.50 m
  lc1: 0.414 m
  lc2: 0.333 m
  d1: 0.02 N*m*s/rad
  d2: 0.14 N*m*s/rad
  c1: 0.02 N*m
  c2: 0.45 N*m
  K: 1.752 N*m/V
  g: 9.81 m/s^2
  Ia: 0.03 kg*m^2
  e2: 0.03 m
limits:
  voltage: 10 V
  elbow_speed: 720 deg/s
  theta2: 170 deg
