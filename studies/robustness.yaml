# How likely the paper's designs are to complete their task on robots that differ from their
# model, against the size of the difference: the elbow's Coulomb friction c2 uniform within
# +-0..40 % and the link masses m1, m2 within +-0..10 %, each task through the runtime stack
# (Supervisor + SimulatedRobot, lock-step), 3 rungs (after the swing-up from hanging for the
# swing-up configs). 200 samples per point (indices from 100000: none a robust design was made
# on), 4 configs x 5 x 3 error sizes: 12,000 tasks, 54 s on 2 threads (one process, measured
# on a 2-core machine that was building at the same time).
#
# The configs are made first by the documented design commands (the robust swing-up's search is
# most of it: 47 s on an idle 2-core machine, 315 s measured on a busy one):
#   mkdir -p out/robustness-configs
#   brachio design ladder --spacing 0.6 -o out/robustness-configs/nominal-ladder.yaml
#   brachio design ladder --spacing 0.6 --robust problems/uncertainty-paper.yaml -o out/robustness-configs/robust-ladder.yaml
#   brachio design problems/paper-swingup-0.6.yaml -o out/robustness-configs/nominal-swingup.yaml
#   brachio design problems/paper-swingup-0.6.yaml --robust problems/uncertainty-paper.yaml -j 2 -o out/robustness-configs/robust-swingup.yaml
# Run: brachio study studies/robustness.yaml   (writes out/robustness/; resumable; under
#      mpirun -np N the samples are shared across the ranks)
study: robustness
description: "Success probability of the nominal and robust 0.6 m ladder and swing-up designs against the c2 and mass errors"
command: verify
parameters:
  configs:
    - {name: nominal-ladder, file: out/robustness-configs/nominal-ladder.yaml, start: ceiling}
    - {name: robust-ladder, file: out/robustness-configs/robust-ladder.yaml, start: ceiling}
    - {name: nominal-swingup, file: out/robustness-configs/nominal-swingup.yaml, start: hanging}
    - {name: robust-swingup, file: out/robustness-configs/robust-swingup.yaml, start: hanging}
  c2_error: [0 %, 10 %, 20 %, 30 %, 40 %]
  mass_error: [0 %, 5 %, 10 %]
  samples: 200
  first_sample: 100000
  rungs: 3
  seed: 1
  threads: 2
outputs:
  table: robustness.csv
  plot: robustness.svg
