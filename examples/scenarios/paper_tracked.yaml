# The paper's first simulation: the tracked vehicle through the maze to (7, 2), H = 1 s.
model: ../models/tracked_car.yaml
maze: ../mazes/paper.yaml
start: {x: 0.8, y: 0.8, theta: 0.0, mode: stop}
goal: {x: 7, y: 2, tolerance: 0.25}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4, t_run: 0.0}
limits: {time: 60}
safety: 0.05            # clearance kept from every wall (m)
