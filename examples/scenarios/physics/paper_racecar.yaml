# The paper's second simulation on a robot that is not the model: PyBullet's MIT RACECAR, driven by
# the supervisor through its joint motors, in the paper's maze scaled by 0.655 (the racecar's
# 0.4585 m length over the paper car's 0.7 m, so corridor width over robot length is the paper's).
# Start and goal are the paper's (0.8, 0.8) and (7, 2) scaled.
model: ../../models/racecar.yaml
maze: {file: ../../mazes/paper.yaml, scale: 0.655}
start: {x: 0.524, y: 0.524, theta: 0.0, u: 0.0, mode: hold_stop}
goal: {x: 4.585, y: 1.31, tolerance: 0.2}
# H = 1.5 s: the racecar turns less sharply for its size than the paper's car (|u| L <= 1.15 against
# 2.1), so it must look further round a corner; with H = 1 s it stops in front of the floor fin
# and, having coasted on past the model's instant stop, finds no trace (README, "Real robots").
controller: {horizon: 1.5, t_min: 0.1, t_max: 0.4}
limits: {time: 60}
safety: 0.04            # m: the walls' half thickness (0.01 m) and 0.03 m of clearance
plant:
  engine: pybullet
  robot: racecar        # pybullet_data/racecar/racecar.urdf
  rate: 240             # engine steps per second
  walls: {height: 0.3, thickness: 0.02}   # m; each box exactly as long as its wall segment
  pose: [2, 3]          # (x, y) is the midpoint of the rear wheels (joints 2, 3)
  motors:               # the low-level controllers the modes command
    # rear wheels, rad/s: v over the wheel radius 0.05 m, and 4.8 % more per (1/m)^2 of curvature,
    # which the racecar loses to scrub in a turn (measured in steady circles, tests/test_physics.py).
    # The front wheels roll free: driven as well, they weaken the steering (1.6 1/m where 2 is asked)
    - {joints: [2, 3], velocity: "v*(1 + 0.048*u**2) / 0.05", force: 20}
    # steering hinges, rad: the angle that gives curvature u in the engine (the inverse, to 2 %, of
    # the measurement below), rate limited to 4 rad/s
    - {joints: [4, 6], position: "atan(u*(0.325 + 0.027*u**2))", max_velocity: 4, force: 10}
  states:               # the states besides the pose, from joint angles q<j> (rad) and speeds w<j> (rad/s)
    u: "tan((q4 + q6)/2) / (0.325 + 0.2*((q4 + q6)/2)**2)"   # curvature the steering angle gives
