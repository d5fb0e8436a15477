walls:
  - [0, 0, four, 0]
