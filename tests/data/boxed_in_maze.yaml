# A box 0.3 m around the car's body: no mode can move for t_min without touching a wall.
walls:
  - [-0.35, -0.35, 0.65, -0.35]
  - [0.65, -0.35, 0.65, 0.35]
  - [0.65, 0.35, -0.35, 0.35]
  - [-0.35, 0.35, -0.35, -0.35]
