# AcroMonk held by either arm (problems/models/acromonk-arms.yaml: both pivots imported from its
# URDF) on its 0.34 m bars: one symmetric ladder orbit per arm, each designed with the model of
# the arm on the pivot (docs/model.md, "Two arms").
#   brachio design problems/acromonk-arms-ladder-0.34.yaml -o acromonk-arms-ladder.yaml
#   brachio run acromonk-arms-ladder.yaml --robot sim --start ceiling --rungs 10
problem: acromonk-arms-ladder-0.34
description: "AcroMonk's two arms on its 0.34 m bars: symmetric ladder orbit for each pivot"
kind: ladder
models:
  plant: models/acromonk-arms.yaml
ladder:
  spacing: 0.34 m
  condition: symmetric
capture:
  tolerance: 0.02 m
integrator:
  rtol: 1e-9
