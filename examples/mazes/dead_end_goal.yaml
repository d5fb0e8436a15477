# A cul-de-sac that points at the goal: the straight line from the start (1, 3) to the goal
# (8.5, 3) runs into a pocket 1.6 m wide closed at x = 7. A greedy controller drives in and
# stalls at its end; the way round passes above or below the pocket.
description: dead end facing the goal (10 m x 6 m)
bounds: [0, 0, 10, 6]
walls:
  - [0, 0, 10, 0]
  - [10, 0, 10, 6]
  - [10, 6, 0, 6]
  - [0, 6, 0, 0]
  - [3, 2.2, 7, 2.2]
  - [3, 3.8, 7, 3.8]
  - [7, 2.2, 7, 3.8]
