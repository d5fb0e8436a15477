# A dead-end corridor 0.9 m wide, too narrow for the wheeled car to turn round in: the car enters
# it driving east and must stop, then reverse out west to the goal at its mouth.
description: dead-end corridor (3 m x 0.9 m) closed at its east end
bounds: [-1.5, 0, 3.5, 2]
walls:
  - [0, 0.55, 1, 0.55]
  - [1, 0.55, 2, 0.55]
  - [2, 0.55, 3, 0.55]
  - [0, 1.45, 1, 1.45]
  - [1, 1.45, 2, 1.45]
  - [2, 1.45, 3, 1.45]
  - [3, 0.55, 3, 1.45]
