# A study file with a spacing in the wrong unit (rad instead of m): `brachio study` must reject
# it as bad input (exit 2) naming parameters.spacing.from, and write nothing.
study: bad-unit
description: "spacing given in rad"
command: design-ladder
parameters:
  spacing: {from: 0.3 rad, to: 0.95 m, count: 5}
  models: [table1]
  condition: symmetric
outputs:
  table: bad-unit.csv
  plot: bad-unit.svg
