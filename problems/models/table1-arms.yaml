# Table 1's robot (problems/models/table1.yaml) with its other pivot: pivot_b is model::Flipped of
# Table 1, the same rigid two-link robot held by its other arm (masses, inertias and lengths
# exchanged, lc1' = l2 - lc2 = 0.167 m, lc2' = l1 - lc1 = 0.086 m; docs/model.md, "Two arms").
model: table1-arms
description: "Table 1 of Nakanishi, Fukuda, Koditschek (ICRA 1998) as arm A on the pivot, and model::Flipped of it as arm B"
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
pivot_b:
  m1: 1.232 kg
  m2: 3.499 kg
  I1: 0.033 kg*m^2
  I2: 0.090 kg*m^2
  l1: 0.50 m
  l2: 0.50 m
  lc1: 0.167 m
  lc2: 0.086 m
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
