bounds: [0, 0, 4]
walls:
  - [0, 0, 4, 0]
