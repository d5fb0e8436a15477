# Stop -> reverse sequencing: the tracked car drives east into a dead end while the goal lies
# behind it at the corridor's mouth. Delta has no forward <-> reverse transition, so the car must
# pass through the stop mode before it can back out.
model: ../models/tracked_car.yaml
maze: ../mazes/dead_end.yaml
start: {x: 1.6, y: 1.0, theta: 0.0, mode: forward_straight}
goal: {x: -0.6, y: 1.0, tolerance: 0.25}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4}
limits: {time: 30}
safety: 0.02
