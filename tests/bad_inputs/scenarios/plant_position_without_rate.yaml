model: ../valid/car.yaml
maze: ../valid/maze.yaml
start: {x: 0.8, y: 0.8, theta: 0.0, mode: stop}
goal: {x: 3, y: 1, tolerance: 0.25}
safety: 0.05
plant:
  engine: pybullet
  robot: racecar
  pose: [2, 3]
  motors:
    - {joints: [2, 3], velocity: "v/0.05", force: 20}
    - {joints: [4, 6], position: "atan(0.325*u)", force: 10}
