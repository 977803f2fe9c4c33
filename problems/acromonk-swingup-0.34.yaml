# AcroMonk hanging at rest from a bar, kicked by a 0.5 N*m elbow torque pulse for 0.1 s (its
# motor is torque-controlled: K = 1 N*m/V, so a "volt" is a newton-metre), pumping the
# pseudo-energy (eq. 9) until the free hook catches the bar 0.34 m ahead. omega is the ladder
# design's for 0.34 m; the search finds (K_e, R) that capture soonest within the drive limits.
#   brachio design problems/acromonk-swingup-0.34.yaml -o acromonk-swingup.yaml
#   brachio run acromonk-swingup.yaml --robot sim --start hanging --rungs 3
problem: acromonk-swingup-0.34
description: "AcroMonk swing-up: 0.5 N*m x 0.1 s kick, the bar 0.34 m ahead"
kind: swingup
models:
  plant: acromonk
swingup:
  spacing: 0.34 m
  kick: {voltage: 0.5 V, duration: 0.1 s}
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
