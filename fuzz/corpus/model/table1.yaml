# Table 1 of Nakanishi, Fukuda, Koditschek (ICRA 1998): the identified robot.
# Limits: elbow_speed is the drive's published 2 x 360 deg/s (sec. 3.1); voltage and theta2
# are not published and are project conventions (see README, "Models").
model: table1
description: "Table 1 of Nakanishi, Fukuda, Koditschek (ICRA 1998): the identified robot"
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
limits:
  voltage: 10 V
  elbow_speed: 720 deg/s
  theta2: 170 deg
