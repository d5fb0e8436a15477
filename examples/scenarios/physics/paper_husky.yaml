# The paper's first simulation on a robot that is not the model: PyBullet's Clearpath Husky (skid
# steer), driven by the supervisor through its four wheel motors, in the paper's maze scaled by
# 1.442 (the Husky's 1.0094 m length over the paper car's 0.7 m, so corridor width over robot
# length is the paper's). Start and goal are the paper's scaled; the start is the paper car's
# centre (0.95, 0.8), as the Husky's pose point is its centre.
model: ../../models/husky.yaml
maze: {file: ../../mazes/paper.yaml, scale: 1.442}
start: {x: 1.37, y: 1.154, theta: 0.0, mode: stop}
goal: {x: 10.094, y: 2.884, tolerance: 0.36}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4}
limits: {time: 60}
safety: 0.08            # m: the walls' half thickness (0.01 m) and 0.07 m of clearance
plant:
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
