# PyBullet's Clearpath Husky in examples/mazes/slalom.yaml (three fins, over, under and over),
# scaled by 1.442 (the robot's length over the paper car's 0.7 m, so corridor width over robot
# length is the paper's); start and goal are the model-plant scenario's (slalom_*.yaml) scaled.
# The exploration cost (no map) with half the paper's: with the paper's cost alone the model, as
# its own plant too, stalls in front of the first fin; with the cost-to-go alone the robot stops
# short of the goal, where a 0.4 s dwell overshoots the point the cost-to-go is read at.
model: ../../models/husky.yaml
maze: {file: ../../mazes/slalom.yaml, scale: 1.442}
start: {x: 1.37, y: 1.154, theta: 0.0, mode: stop}
goal: {x: 10.31, y: 2.884, tolerance: 0.3605}
controller: {horizon: 1.4, t_min: 0.1, t_max: 0.4}
parameters: {w_goal: 0.5, w_path: 1}
limits: {time: 100}
safety: 0.072          # m: the paper's 0.05 scaled (covers the walls' half thickness); 0.172, with the Husky's coast, reached fewer goals (README)
sensing: {range: 3.605}
explore: {resolution: 0.1442, clearance: 0.2884}
plant: {file: husky.plant.yaml}
