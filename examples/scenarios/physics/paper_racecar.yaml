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
safety: 0.083          # m: the paper's 0.05 scaled, plus 0.05 m for the coast after a stop (README, "Scale")
plant: {file: racecar.plant.yaml}   # the robot, its motors and its measured state
