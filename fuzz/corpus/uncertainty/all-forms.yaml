uncertainty: t
seed: 3
plant:
  m1: {distribution: normal, relative: 10 %}
  K: {distribution: lognormal, relative: 20 %}
robot:
  cable_drag: {distribution: uniform, from: 0.1 N*m*s/rad, to: 0.3 N*m*s/rad}
  close_time: {fixed: 0.04 s}
  packet_loss: {distribution: uniform, absolute: 0.01}
