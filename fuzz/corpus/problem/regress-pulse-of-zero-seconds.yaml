# Ther catches the bar 0.6 m ahead. omethe drive limits.
#   brachio design problems/paper-swl -o swingup.yaml
problem: paper-swingup-0.6
description: "The paperingup-tuned, 3 V x 0.1 s kick, the bar 0.6 m ahead (sec. 4.2.2)"
kind: swingup
models:
  plant: swingup-tuned
swingup:
  spacing: 0.6 m
  kick: {voltage: 3 V, duration: 0.0 s}
  search:
    ke: {from: 0.01 s/rad^2, to: 1.5 s/rad^2}
    energy_ratio: {from: 0.9, to: 1.3}
    objective: time
    seed: 1
  horizon: 15 s
  side: front
  limit_margin: 1
capture:
  tolerance: 0.02 m
integrator:
  rtol: 1e-9
