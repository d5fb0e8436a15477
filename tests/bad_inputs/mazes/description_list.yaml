description: [box]
walls:
  - [0, 0, 4, 0]
