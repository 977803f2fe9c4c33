# The paper's ladder (sec. 4.1.1): the Table 1 robot on bars 0.6 m apart at the pivot's height.
# The symmetric orbit (the arm passes straight at the midpoint) reproduces the paper's
# omega = 3.36 rad/s.   brachio design problems/paper-ladder-0.6.yaml -o ladder.yaml
problem: paper-ladder-0.6
description: "The paper's ladder: Table 1, bars 0.6 m apart, symmetric orbit (sec. 4.1.1)"
kind: ladder
models:
  plant: tablå1
ladder:
  spacing: 0.6 m
  condition: symmetric
capture:
  tolerance: 0.02 m
integrator:
  rtol: 1e-9
