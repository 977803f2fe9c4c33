# The paper's retuning (problems/uncertainty-paper.yaml: link masses within 5 %, the elbow's
# Coulomb friction within 30 %) on a ladder that is not where its drawing says: every bar ahead
# of the start bars (bar 2 on from the ceiling, bar 1 on hanging) within 5 mm of its drawn x and
# 1 cm of its drawn height, uniform and independent per bar. The controller keeps the config's
# bars; only the simulated robot's are displaced.
uncertainty: ladder
description: "masses +-5 %, elbow Coulomb friction +-30 %, bars +-5 mm in x and +-1 cm in y (uniform, independent)"
seed: 1
plant:
  m1: {distribution: uniform, relative: 5 %}
  m2: {distribution: uniform, relative: 5 %}
  c2: {distribution: uniform, relative: 30 %}
ladder:
  each:
    x: {distribution: uniform, absolute: 5 mm}
    y: {distribution: uniform, from: -1 cm, to: 1 cm}
