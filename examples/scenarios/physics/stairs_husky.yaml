# PyBullet's Clearpath Husky in examples/mazes/stairs.yaml (a staircase of shelves), scaled by 1.442
# (the robot's length over the paper car's 0.7 m, so corridor width over robot length is the
# paper's); start and goal are the model-plant scenario's (stairs_*.yaml) scaled, the
# paper's plain cost.
model: ../../models/husky.yaml
maze: {file: ../../mazes/stairs.yaml, scale: 1.442}
start: {x: 1.37, y: 0.8652, theta: 0.0, mode: stop}
goal: {x: 10.31, y: 2.884, tolerance: 0.3605}
controller: {horizon: 1.4, t_min: 0.1, t_max: 0.4}
limits: {time: 60}
safety: 0.072          # m: the paper's 0.05 scaled (covers the walls' half thickness); 0.172, with the Husky's coast, reached fewer goals (README)
plant: {file: husky.plant.yaml}
