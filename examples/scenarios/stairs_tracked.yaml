# The tracked car through examples/mazes/stairs.yaml to (7, 2) with the paper's controller.
model: ../models/tracked_car.yaml
maze: ../mazes/stairs.yaml
start: {x: 0.8, y: 0.6, theta: 0.0, mode: stop}
goal: {x: 7, y: 2, tolerance: 0.25}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4}
limits: {time: 60}
safety: 0.05
