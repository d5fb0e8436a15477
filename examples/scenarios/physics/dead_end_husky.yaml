# PyBullet's Clearpath Husky in examples/mazes/dead_end.yaml (a dead-end corridor too narrow to turn
# in: in, stop, and back out), scaled by 1.442 (the robot's length over the paper car's 0.7 m, so
# corridor width over robot length is the paper's); start and goal are the model-plant
# scenario's (dead_end_*.yaml) scaled, the paper's plain cost.
model: ../../models/husky.yaml
maze: {file: ../../mazes/dead_end.yaml, scale: 1.442}
start: {x: 2.523, y: 1.442, theta: 0.0, mode: stop}
goal: {x: -0.6489, y: 1.442, tolerance: 0.3605}
controller: {horizon: 1.4, t_min: 0.1, t_max: 0.4}
limits: {time: 30}
safety: 0.072          # m: the paper's 0.05 scaled (covers the walls' half thickness); 0.172, with the Husky's coast, reached fewer goals (README)
plant: {file: husky.plant.yaml}
