# brachio controller config: what the runtime controller executes. Units on every number.
schema: brachio.controller-config
schema_version: 1
law:
  kind: swingup
  swingup:  # eq. (9): theta'' = -omega^2 theta - K_e (E - R E*_nom) theta'
    omega: 3.3353577233233547 rad/s  # target frequency of theta
    ke: 0.15931605943291133 s/rad^2  # energy-pumping gain K_e
    energy_ratio: 1.2880058990542085  # R: E* = R (1/2) omega^2 (pi/2)^2
    pumping: velocity  # velocity (eq. 9) or printed-eq10 (comparison only)
    kick:  # the pulse before the law starts, as designed
      voltage: 3 V  # its sign picks the direction
      duration: 0.1 s
rungs:  # spacing to the next bar and the ladder omega designed for it
  - spacing: 0.6 m
    omega: 3.3353577233233547 rad/s
timing:
  control_rate: 500 Hz
  gripper_open_lead: 0.08 s  # open command before the law starts
  watchdog: 0.05 s  # no fresh sensor reading this long: safe stop
capture:
  tolerance: 0.02 m
model:  # the controller's model: what the law cancels
  name: "swingup-tuned"
  description: "Table 1 with the swing-up tuning of sec. 4.2.2 (m1, m2 changed)"
  parameters:
    m1: 3.39 kg  # mass of link 1 (pivot side, with the elbow motors)
    m2: 1.3 kg  # mass of link 2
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
  created: "2026-12-15T17:50:50Z"
  command: "brachio design problems/paper-swingup-0.6.yaml -o x.yaml"
  solver_status: "converged"
  residual: 0.019999999999972512
  condition: "swingup-search-time"
  problem: "problems/paper-swingup-0.6.yaml"  # the design problem file
  problem_sha256: "2dd45eda96a1be69d78c1d3bd71fe48a99089db900eccd5a853c2330915e2d7d"  # SHA-256 of its bytes
