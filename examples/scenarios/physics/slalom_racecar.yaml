# PyBullet's MIT RACECAR in examples/mazes/slalom.yaml (three fins, over, under and over),
# scaled by 0.655 (the robot's length over the paper car's 0.7 m, so corridor width over robot
# length is the paper's); start and goal are the model-plant scenario's (slalom_*.yaml) scaled.
# The exploration cost (no map) with half the paper's: with the paper's cost alone the model, as
# its own plant too, stalls in front of the first fin; with the cost-to-go alone the robot stops
# short of the goal, where a 0.4 s dwell overshoots the point the cost-to-go is read at.
model: ../../models/racecar.yaml
maze: {file: ../../mazes/slalom.yaml, scale: 0.655}
start: {x: 0.524, y: 0.524, theta: 0.0, u: 0.0, mode: hold_stop}
goal: {x: 4.585, y: 1.31, tolerance: 0.1638}
controller: {horizon: 1.5, t_min: 0.1, t_max: 0.4}
parameters: {w_goal: 0.5, w_path: 1}
limits: {time: 100}
safety: 0.083          # m: the paper's 0.05 scaled, plus 0.05 m for the coast after a stop (README, "Scale")
sensing: {range: 1.638}
explore: {resolution: 0.0655, clearance: 0.131}
plant: {file: racecar.plant.yaml}
