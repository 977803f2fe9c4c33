# A hand-written valid controller config (schema brachio.controller-config v2) for the config
# and CLI tests: Table 1 model, a regular ladder of 0.6 m and one rung with the paper's
# omega = 3.36 rad/s.
schema: brachio.controller-config
schema_version: 2
law:
  kind: ladder
ladder:
  spacing: 0.6 m
rungs:
  - omega: 3.36 rad/s
timing:
  control_rate: 500 Hz
  gripper_open_lead: 0.08 s
capture:
  tolerance: 0.02 m
  max_speed: 2 m/s
model:
  name: "table1"
  description: "Table 1 of the paper"
  parameters:
    m1: 3.499 kg
    m2: 1.232 kg
    I1: 0.09 kg*m^2
    I2: 0.033 kg*m^2
    l1: 0.5 m
    l2: 0.5 m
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
provenance:
  tool: "brachio 0.1.0"
  git_revision: "0123456789ab"
  created: "2026-01-01T00:00:00Z"
  command: "written by hand for tests/config_test.cc"
  solver_status: "converged"
  residual: 1e-10
  condition: "symmetric"
