model: ../valid/car.yaml
maze: ../valid/maze.yaml
start: {x: 0.8, y: 0.8, theta: 0.0, mode: stop}
goal: {x: 3, y: 1, tolerance: 0.25}
schedule:
  - {t: 2, parameters: {v_max: 0}}
