# PyBullet's MIT RACECAR in examples/mazes/dead_end.yaml (a dead-end corridor too narrow to turn in:
# in, stop, and back out), scaled by 0.655 (the robot's length over the paper car's 0.7 m, so
# corridor width over robot length is the paper's); start and goal are the model-plant
# scenario's (dead_end_*.yaml) scaled, the paper's plain cost.
model: ../../models/racecar.yaml
maze: {file: ../../mazes/dead_end.yaml, scale: 0.655}
start: {x: 1.048, y: 0.655, theta: 0.0, u: 0.0, mode: hold_stop}
goal: {x: -0.393, y: 0.655, tolerance: 0.1638}
controller: {horizon: 1.5, t_min: 0.1, t_max: 0.4}
limits: {time: 30}
safety: 0.083          # m: the paper's 0.05 scaled, plus 0.05 m for the coast after a stop (README, "Scale")
plant: {file: racecar.plant.yaml}
