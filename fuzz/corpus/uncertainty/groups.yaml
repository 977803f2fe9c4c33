uncertainty: groups
description: "correlated masses (one rho) and a correlated triple (a matrix)"
seed: 3
plant:
  m1: {distribution: normal, relative: 5 %}
  m2: {distribution: lognormal, relative: 5 %}
  I1: {distribution: normal, relative: 10 %}
  I2: {distribution: uniform, relative: 10 %}
  c2: {distribution: uniform, from: 0.3 N*m, to: 0.6 N*m}
groups:
  - name: masses
    members: [m1, m2]
    correlation: 0.8
  - name: rest
    members: [I1, I2, c2]
    correlation: [[1, 0.5, 0], [0.5, 1, -0.2], [0, -0.2, 1]]
