# The tracked car boxed in, asked to keep 0.4 m from walls it is 0.15 m from: every trace is
# blocked at the first decision, so the hook runs.
model: ../../examples/models/tracked_car.yaml
maze: boxed_in_maze.yaml
start: {x: 0.0, y: 0.0, theta: 0.0, mode: stop}
goal: {x: 5, y: 0, tolerance: 0.25}
hook: crash_hook.py:relax
safety: 0.4          # more than the 0.15 m the box leaves: blocked from the start
