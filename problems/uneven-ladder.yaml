problem: uneven-ladder
description: "A ladder built by hand: bars 0.45 to 0.75 m apart, each within 0.12 m of the one before in height (Table 1 robot, from the ceiling)"
kind: ladder
models:
  plant: table1
ladder:
  # bar 0 at the origin, x ahead, y up; the robot starts on bars 0 and 1 and takes the rest in order
  bars:
    - {x: 0 m, y: 0 m}
    - {x: 0.6 m, y: 0 m}
    - {x: 1.15 m, y: 0.08 m}
    - {x: 1.75 m, y: 0 m}
    - {x: 2.25 m, y: -0.1 m}
    - {x: 2.9 m, y: -0.05 m}
    - {x: 3.5 m, y: 0.05 m}
  condition: reach
