# The valid scenario every file in ../scenarios/ breaks in one place.
model: car.yaml
maze: maze.yaml
start: {x: 0.8, y: 0.8, theta: 0.0, mode: stop}
goal: {x: 3, y: 1, tolerance: 0.25}
parameters: {goal_x: 3, goal_y: 1}
controller: {horizon: 1.0, t_min: 0.1, t_max: 0.4}
limits: {time: 20}
safety: 0.02
