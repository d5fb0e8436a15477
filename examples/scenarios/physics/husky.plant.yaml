# PyBullet's Clearpath Husky as the plant of examples/models/husky.yaml: the low-level controllers
# the modes command (README, "Real robots").
engine: pybullet
robot: husky          # pybullet_data/husky/husky.urdf
rate: 240
walls: {height: 0.5, thickness: 0.02}
pose: [2, 3, 4, 5]    # (x, y) is the midpoint of the four wheels
motors:
  # wheel speed (rad/s) = track speed / wheel radius 0.17775 m. A skid-steer robot turns less
  # than its 0.571 m track says: at 1.442 m/s it drives the model's curvature 1.387 1/m with the
  # track speeds v (1 -+ 0.77 u), an effective track of 1.54 m (measured in steady circles,
  # tests/test_physics.py repeats it)
  - {joints: [2, 4], velocity: "v*(1 - 0.77*u)/0.17775", force: 60}   # left wheels
  - {joints: [3, 5], velocity: "v*(1 + 0.77*u)/0.17775", force: 60}   # right wheels
