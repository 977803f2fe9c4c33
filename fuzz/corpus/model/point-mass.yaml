# The simplified model of the authors' earlier paper ([8] in the ICRA 1998 paper): point masses
# at the link ends, mass ratio m1/m2 = 3, total 4.8 kg, lossless, direct torque control
# (K = 1 N*m/V, so the "voltage" is the elbow torque in N*m).
# Limits: the idealised model has no drive; the limits are generous conventions so that they
# never bind, except theta2 (the links cannot fold through each other).
model: point-mass
description: "Point masses at the link ends, m1/m2 = 3, lossless, direct torque ([8])"
parameters:
  m1: 3.6 kg
  m2: 1.2 kg
  I1: 0 kg*m^2
  I2: 0 kg*m^2
  l1: 0.5 m
  l2: 0.5 m
  lc1: 0.5 m
  lc2: 0.5 m
  d1: 0 N*m*s/rad
  d2: 0 N*m*s/rad
  c1: 0 N*m
  c2: 0 N*m
  K: 1 N*m/V
  g: 9.81 m/s^2
limits:
  voltage: 1000 V
  elbow_speed: 100 rad/s
  theta2: 170 deg
