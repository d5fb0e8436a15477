# A small maze for the engine plants (tests/test_physics.py): a 3 m x 1.6 m room with a fin rising
# from the floor in the middle; from the start (left, low) to the goal (right, low) the robot must
# climb round the fin's top. Made for the racecar (a run reaches the goal); scaled by 2.2 for the
# Husky it serves the wall checks only.
bounds: [0, 0, 3, 1.6]
walls:
  - [0, 0, 1.5, 0]
  - [1.5, 0, 3, 0]
  - [0, 1.6, 1.5, 1.6]
  - [1.5, 1.6, 3, 1.6]
  - [0, 0, 0, 1.6]
  - [3, 0, 3, 1.6]
  - [1.5, 0, 1.5, 0.6]
