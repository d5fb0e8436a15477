# The classic U-shaped trap: a cup open towards the start (1, 4) with the goal (8, 4) behind its
# bottom. Following the distance to the goal leads straight into the cup.
description: U-shaped trap (10 m x 8 m)
bounds: [0, 0, 10, 8]
polygons:
  - [[0, 0], [10, 0], [10, 8], [0, 8]]          # outer boundary
walls:
  - [3.5, 2, 6, 2]
  - [6, 2, 6, 6]
  - [6, 6, 3.5, 6]
