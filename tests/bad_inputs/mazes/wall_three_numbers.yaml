walls:
  - [0, 0, 4]
