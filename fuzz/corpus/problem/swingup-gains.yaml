problem: swingup-gains
kind: swingup
models:
  plant: models/x.yaml
swingup:
  spacing: 0.6 m
  omega: 3.36 rad/s
  kick: {speed: 0.5 rad/s}
  gains: {ke: 0.47 s/rad^2, energy_ratio: 1.1}
  horizon: 15 s
  side: either
  limit_margin: 0.9
