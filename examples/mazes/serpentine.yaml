# A serpentine: three baffles alternately leave a gap at the right and at the left, and the goal
# (1, 5.25) lies straight above the start (1, 0.75). The paper's plain cost pulls the car up
# against the first baffle, where it stalls; the way round is 20 m of corridor 1.5 m wide.
description: serpentine of three baffles (8 m x 6 m), goal above the start
bounds: [0, 0, 8, 6]
rectangles:
  - [0, -0.05, 8, 0]        # outer walls as thin boxes
  - [0, 6, 8, 6.05]
  - [-0.05, 0, 0, 6]
  - [8, 0, 8.05, 6]
  - [0, 1.5, 6.4, 1.55]     # baffles
  - [1.6, 3.0, 8, 3.05]
  - [0, 4.5, 6.4, 4.55]
