# The exploration cost without and with the car models' terminal cost (w_tail = 1: the running
# cost still to come after the horizon, as if the car went on along the cost-to-go at 1 m/s) on the
# mazes of examples/sweeps/explore.yaml, both cars, two horizons, and the terminal cost again with the
# 5 ms deadline of the tight-passage bench: 16 scenarios x 3 variants x 2 horizons = 96 runs. It
# checks that the terminal cost, which the tight passages need (bench/tight.py), loses nothing where
# there is room.
description: the exploration cost with and without the terminal cost, on unseen mazes
scenarios:
  - ../scenarios/micromouse/50_tracked.yaml
  - ../scenarios/micromouse/50_wheeled.yaml
  - ../scenarios/micromouse/aamc15_tracked.yaml
  - ../scenarios/micromouse/aamc15_wheeled.yaml
  - ../scenarios/micromouse/zigzag_tracked.yaml
  - ../scenarios/micromouse/zigzag_wheeled.yaml
  - ../scenarios/micromouse/training_tracked.yaml
  - ../scenarios/micromouse/training_wheeled.yaml
  - ../scenarios/explore_serpentine_tracked.yaml
  - ../scenarios/explore_serpentine_wheeled.yaml
  - ../scenarios/explore_dead_end_goal_tracked.yaml
  - ../scenarios/explore_dead_end_goal_wheeled.yaml
  - ../scenarios/explore_u_trap_tracked.yaml
  - ../scenarios/explore_u_trap_wheeled.yaml
  - ../scenarios/explore_blind_alley_tracked.yaml
  - ../scenarios/explore_blind_alley_wheeled.yaml
variants:
  explore: {parameters.w_goal: 0, parameters.w_path: 1}
  explore_tail: {parameters.w_goal: 0, parameters.w_path: 1, parameters.w_tail: 1}
  explore_tail_5ms: {parameters.w_goal: 0, parameters.w_path: 1, parameters.w_tail: 1, controller.deadline: 0.005}
grid:
  controller.horizon: [1.0, 1.5]
  limits.time: [300]
