# The paper's swing-up (sec. 4.2.2): the robot, with the swing-up tuning of its model, hangs at
# rest from a bar, is kicked by a 3 V pulse for 0.1 s and pumps the pseudo-energy (eq. 9) until
# the free gripper catches the bar 0.6 m ahead. omega is the ladder design's for 0.6 m; the
# search finds (K_e, R) that capture soonest within the drive limits.
#   brachio design problems/paper-swingup-0.6.yaml -o swingup.yaml
problem: paper-swingup-0.6
description: "The paper's swing-up: swingup-tuned, 3 V x 0.1 s kick, the bar 0.6 m ahead (sec. 4.2.2)"
kind: swingup
models:
  plant: swingup-tuned
swingup:
  spacing: 0.6 m
  kick: {voltage: 3 V, duration: 0.1 s}
  search:
    ke: {from: 0.01 s/rad^2, to: 1.5 s/rad^2}
    energy_ratio: {from: 0.9, to: 1.3}
    objective: time
    seed: 1
  horizon: 15 s
  side: front
  limit_margin: 0.9
capture:
  tolerance: 0.02 m
integrator:
  rtol: 1e-9
