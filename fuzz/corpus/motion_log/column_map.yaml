columns:
  time: {column: meas_time, unit: s}
  theta1: {column: shoulder_meas_pos, unit: rad, sign: 1, offset: -0.063606 rad}
  theta2: {column: elbow_meas_pos, unit: deg}
  theta1_dot: {column: shoulder_meas_vel, unit: rad/s}
  input: {column: elbow_meas_tau, unit: N*m, sign: -1}
nan: skip
