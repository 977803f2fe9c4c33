# Column map for the AcroMonk recording BF_pd_5x.csv (../shared/data/acromonk/, BSD 3-Clause,
# LICENSE beside the data) while hook_2 holds the bar: swings 2 and 4,
#   BF_pd_5x.csv@2.4295:4.3086,7.1246:8.8138
# The evidence for every sign, offset and window is in acromonk-columns.yaml. Here the lab's
# shoulder is the angle of the holding link (now the one with hook_2) in the same sense and with
# the same 0.063606 rad hook offset (the URDF's hook_2 sits 0.02 m off the link axis as hook_1
# does), while elbow_meas_pos, elbow_meas_vel and elbow_meas_tau keep the motor's sense, which is
# now the opposite of brachio's theta2 (link 2 relative to the link that holds): sign -1.
columns:
  time: {column: meas_time, unit: s}
  theta1: {column: shoulder_meas_pos, unit: rad, sign: 1, offset: -0.063606 rad}
  theta2: {column: elbow_meas_pos, unit: rad, sign: -1, offset: 0 rad}
  theta1_dot: {column: shoulder_meas_vel, unit: rad/s, sign: 1}
  theta2_dot: {column: elbow_meas_vel, unit: rad/s, sign: -1}
  input: {column: elbow_meas_tau, unit: N*m, sign: -1}
nan: skip
