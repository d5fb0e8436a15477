# Exploration: the tracked car has no map of examples/mazes/serpentine.yaml. It senses walls within 2.5 m in
# line of sight, remembers them, and follows the shortest path over the walls seen so far
# (unknown space counted as open) through cost_to_go(x, y) in the model's running cost.
model: ../models/tracked_car.yaml
maze: ../mazes/serpentine.yaml
start: {x: 1.0, y: 0.75, theta: 0.0, mode: stop}
goal: {x: 1.0, y: 5.25, tolerance: 0.3}
parameters: {w_goal: 0, w_path: 1}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4}
limits: {time: 200}
safety: 0.05
sensing: {range: 2.5}
explore: {resolution: 0.1, clearance: 0.2}
