# Which swing-up gains (K_e, R) catch the next bar 0.6 m away, for the swing-up-tuned robot
# kicked to theta_dot = 0.5 rad/s: the paper's case (sec. 4.2). omega is the ladder design.
# Run: brachio study studies/swingup-capture-map.yaml   (writes out/swingup-capture-map/)
study: swingup-capture-map
description: "Capture time and closest approach over K_e 0.01-1.5 and R 0.9-1.3, swingup-tuned, 0.6 m"
command: map-swingup
parameters:
  spacing: 0.6 m
  model: swingup-tuned
  ke: {from: 0.01, to: 1.5, count: 60}
  energy_ratio: {from: 0.9, to: 1.3, count: 41}
  kick_speed: 0.5 rad/s
  tolerance: 0.02 m
  threads: 2
outputs:
  table: swingup-capture-map.csv
  plot: swingup-capture-map.png
