# The ladder frequency omega against the bar spacing d for the paper's robot models.
# Run: brachio study studies/omega-vs-spacing.yaml   (writes out/omega-vs-spacing/)
study: omega-vs-spacing
description: "Ladder omega (symmetric condition) against spacing, 0.3 to 0.95 m, for three models"
command: design-ladder
parameters:
  spacing: {from: 0.3 m, to: 0.95 m, count: 66}
  models: [table1, ladder-tuned, point-mass]
  condition: symmetric
outputs:
  table: omega-vs-spacing.csv
  plot: omega-vs-spacing.svg
