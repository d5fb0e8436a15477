# A valid 4 m x 3 m box with one inner wall, referenced by the malformed scenarios.
description: box with one inner wall
bounds: [0, 0, 4, 3]
walls:
  - [0, 0, 4, 0]
  - [4, 0, 4, 3]
  - [4, 3, 0, 3]
  - [0, 3, 0, 0]
  - [2, 0, 2, 1.5]
