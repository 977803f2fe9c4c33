problem: irregular
kind: ladder
models:
  plant: table1
  controller: ladder-tuned
ladder:
  spacing: [0.5 m, 0.6 m, 0.55 m]
  condition: reach
capture:
  tolerance: 0.03 m
