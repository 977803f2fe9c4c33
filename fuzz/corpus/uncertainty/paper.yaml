# The uncertainty of the paper's own retuning (sec. 4.3): the plant's link masses within 5 %
# and the elbow's Coulomb friction within 30 % of the model, uniform and independent. The
# runtime's sensor and gripper models stay at their defaults (gyro bias 0.005 rad/s, noise
# 0.002 rad/s, drift 0.0005 rad/s per sqrt(s); release 0.08-0.1 s after the open command;
# closing in 30 ms), seeded per sample.
uncertainty: paper
description: "masses +-5 %, elbow Coulomb friction +-30 % (uniform, independent)"
seed: 1
plant:
  m1: {distribution: uniform, relative: 5 %}
  m2: {distribution: uniform, relative: 5 %}
  c2: {distribution: uniform, relative: 30 %}
