# A reconstruction of the maze of the paper's Figures 2 and 3: the paper gives no coordinates,
# so this layout is ours, made consistent with its text. The goal (7, 2) sits on the right side
# at middle height; every wall piece is at most 1 m long, so with H = 1 s at 1 m/s the controller
# can "look around the corner"; the start (0.8, 0.8) is out of sight of the goal and the way
# there turns three corners (the end of the start corridor, a fin from the floor, a fin from the
# ceiling);
# corridors are at least 1.2 m wide so the 0.7 m x 0.4 m car can turn.
description: reconstruction of the paper's maze (8 m x 4 m, goal (7, 2))
bounds: [0, 0, 8, 4]
walls:
  # outer boundary, in 1 m pieces
  - [0, 0, 1, 0]
  - [1, 0, 2, 0]
  - [2, 0, 3, 0]
  - [3, 0, 4, 0]
  - [4, 0, 5, 0]
  - [5, 0, 6, 0]
  - [6, 0, 7, 0]
  - [7, 0, 8, 0]
  - [0, 4, 1, 4]
  - [1, 4, 2, 4]
  - [2, 4, 3, 4]
  - [3, 4, 4, 4]
  - [4, 4, 5, 4]
  - [5, 4, 6, 4]
  - [6, 4, 7, 4]
  - [7, 4, 8, 4]
  - [0, 0, 0, 1]
  - [0, 1, 0, 2]
  - [0, 2, 0, 3]
  - [0, 3, 0, 4]
  - [8, 0, 8, 1]
  - [8, 1, 8, 2]
  - [8, 2, 8, 3]
  - [8, 3, 8, 4]
  # the ceiling of the start corridor: hides the goal from the start (corner 1 at its end)
  - [0.0, 1.5, 0.9, 1.5]
  - [0.9, 1.5, 1.8, 1.5]
  - [1.8, 1.5, 2.5, 1.5]
  # a fin rising from the floor: the car climbs around its top (corner 2)
  - [3.6, 0.0, 3.6, 0.8]
  - [3.6, 0.8, 3.6, 1.6]
  # a fin hanging from the ceiling before the goal: the car passes below its end (corner 3)
  - [5.4, 4.0, 5.4, 3.1]
  - [5.4, 3.1, 5.4, 2.3]
