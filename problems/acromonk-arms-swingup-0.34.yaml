# AcroMonk held by either arm (problems/models/acromonk-arms.yaml) swinging up from hanging on
# arm A to the bar 0.34 m ahead, then flying the ladder: the swing-up law cancels pivot A's
# model, and the config carries the ladder omega of each arm (the first ladder swing after the
# swing-up has arm B on the pivot; docs/model.md, "Two arms").
#   brachio design problems/acromonk-arms-swingup-0.34.yaml -o acromonk-arms-swingup.yaml
#   brachio run acromonk-arms-swingup.yaml --robot sim --start hanging --rungs 10
problem: acromonk-arms-swingup-0.34
description: "AcroMonk's two arms: swing-up from arm A with a 0.5 N*m x 0.1 s kick, the bar 0.34 m ahead, then one ladder omega per arm"
kind: swingup
models:
  plant: models/acromonk-arms.yaml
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
