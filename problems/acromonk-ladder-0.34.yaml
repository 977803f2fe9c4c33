# AcroMonk (problems/models/acromonk.yaml, imported from its URDF) on its own ladder: bars 0.34 m
# apart at the pivot's height, the symmetric orbit (the arm passes straight at the midpoint).
#   brachio design problems/acromonk-ladder-0.34.yaml -o acromonk-ladder.yaml
#   brachio run acromonk-ladder.yaml --robot sim --start ceiling --rungs 3
problem: acromonk-ladder-0.34
description: "AcroMonk on its 0.34 m bars: symmetric ladder orbit"
kind: ladder
models:
  plant: acromonk
ladder:
  spacing: 0.34 m
  condition: symmetric
capture:
  tolerance: 0.02 m
integrator:
  rtol: 1e-9
