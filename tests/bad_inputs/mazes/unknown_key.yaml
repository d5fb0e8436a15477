walls:
  - [0, 0, 4, 0]
start: [1, 1]
