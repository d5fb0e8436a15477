bounds: [4, 3, 0, 0]
walls:
  - [0, 0, 4, 0]
