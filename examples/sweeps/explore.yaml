# The paper's cost against the exploration cost, on mazes built to trap a greedy controller,
# for both cars and two horizons. Every scenario senses walls and keeps a memory; the variants
# choose the running cost: the squared distance to the goal, or the squared cost-to-go.
description: paper cost vs exploration cost on trap mazes
scenarios:
  - ../scenarios/explore_serpentine_tracked.yaml
  - ../scenarios/explore_serpentine_wheeled.yaml
  - ../scenarios/explore_dead_end_goal_tracked.yaml
  - ../scenarios/explore_dead_end_goal_wheeled.yaml
  - ../scenarios/explore_u_trap_tracked.yaml
  - ../scenarios/explore_u_trap_wheeled.yaml
variants:
  paper: {parameters.w_goal: 1, parameters.w_path: 0}
  explore: {parameters.w_goal: 0, parameters.w_path: 1}
grid:
  controller.horizon: [1.0, 1.5]
  limits.time: [60]
