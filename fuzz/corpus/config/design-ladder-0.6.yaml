# brachio controller config: what the runtime controller executes. Units on every number.
schema: brachio.controller-config
schema_version: 1
law:
  kind: ladder
rungs:  # spacing to the next bar and the ladder omega designed for it
  - spacing: 0.6 m
    omega: 3.35877024272564 rad/s
timing:
  control_rate: 500 Hz
  gripper_open_lead: 0.08 s  # open command before the law starts
  watchdog: 0.05 s  # no fresh sensor reading this long: safe stop
capture:
  tolerance: 0.02 m
model:  # the controller's model: what the law cancels
  name: "table1"
  description: "Table 1 of Nakanishi, Fukuda, Koditschek (ICRA 1998): the identified robot"
  parameters:
    m1: 3.499 kg  # mass of link 1 (pivot side, with the elbow motors)
    m2: 1.232 kg  # mass of link 2
    I1: 0.09 kg*m^2  # inertia of link 1 about its centre of mass
    I2: 0.033 kg*m^2  # inertia of link 2 about its centre of mass
    l1: 0.5 m  # length of link 1 (pivot to elbow)
    l2: 0.5 m  # length of link 2 (elbow to free gripper)
    lc1: 0.414 m  # pivot to centre of mass of link 1
    lc2: 0.333 m  # elbow to centre of mass of link 2
    d1: 0.02 N*m*s/rad  # viscous friction at the pivot
    d2: 0.14 N*m*s/rad  # viscous friction at the elbow
    c1: 0.02 N*m  # Coulomb friction at the pivot
    c2: 0.45 N*m  # Coulomb friction at the elbow
    K: 1.752 N*m/V  # elbow torque constant (tau = K v_r)
    g: 9.81 m/s^2  # gravitational acceleration
  limits:
    voltage: 10 V  # largest |v_r| the motor driver accepts
    elbow_speed: 12.566370614359172 rad/s  # largest |theta2_dot| of the elbow drive
    theta2: 2.9670597283903604 rad  # largest |theta2| before the mechanical stop
provenance:
  tool: "brachio 0.1.0"
  git_revision: "084f8c79c193"
  created: "2026-12-15T17:50:48Z"
  command: "brachio design ladder --spacing 0.6 -o x.yaml"
  solver_status: "converged"
  residual: 9.544740519227006e-10
  condition: "symmetric"
