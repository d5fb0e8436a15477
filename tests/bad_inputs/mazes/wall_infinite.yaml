walls:
  - [0, 0, .inf, 0]
