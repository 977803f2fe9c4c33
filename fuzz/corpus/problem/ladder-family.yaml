problem: family
description: "omega against d"
kind: ladder
models: {plant: point-mass}
ladder:
  spacing: {from: 0.3 m, to: 0.95 m, count: 66}
  condition: symmetric
integrator:
  rtol: 1e-8
