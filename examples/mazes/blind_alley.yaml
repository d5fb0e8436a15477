# A blind alley too narrow to turn in: the corridor along the bottom is 0.78 m wide, less than the
# car's diagonal (0.81 m), and runs 7 m east toward the goal before it is closed at x = 9. The car
# starts inside facing the closed end, which is beyond its sensing range; once it sees the end it
# can only stop and back out to the room at x < 2, then drive round above the corridor.
description: blind alley, too narrow to turn (12 m x 6 m)
bounds: [0, 0, 12, 6]
walls:
  - [0, 0, 12, 0]
  - [12, 0, 12, 6]
  - [12, 6, 0, 6]
  - [0, 6, 0, 0]
  - [2, 0.78, 9, 0.78]
  - [9, 0, 9, 0.78]
