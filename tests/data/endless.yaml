# A goal no car can reach (behind a wall, far away) and a long limit: a run to interrupt.
model: ../../examples/models/wheeled_car.yaml
maze: ../../examples/mazes/paper.yaml
start: {x: 0.8, y: 0.8, theta: 0.0, u: 0.0, mode: hold_stop}
goal: {x: 7, y: 3.6, tolerance: 0.01}
limits: {time: 100000}
