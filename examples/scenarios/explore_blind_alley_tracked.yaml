# Reversing out of a dead end: the tracked car starts in examples/mazes/blind_alley.yaml, a corridor
# too narrow to turn in whose closed end it cannot see yet. When the end comes into sight the
# cost-to-go leads back out, and the only way there is stop -> reverse (the model forbids going
# from forward to reverse without a full stop).
model: ../models/tracked_car.yaml
maze: ../mazes/blind_alley.yaml
start: {x: 3.0, y: 0.39, theta: 0.0, mode: stop}
goal: {x: 10.5, y: 2.5, tolerance: 0.3}
parameters: {w_goal: 0, w_path: 1}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4}
limits: {time: 120}
safety: 0.05
sensing: {range: 2.5}
explore: {resolution: 0.1, clearance: 0.1}
