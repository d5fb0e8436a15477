# Both PyBullet robots (issue 13) through the paper maze, the three example mazes (paper cost) and
# the four shared micromouse mazes (exploration cost, no map), each maze scaled by the robot's
# length over the paper car's 0.7 m (racecar 0.655, Husky 1.442); three controller variants: plain,
# the margin grown by the largest prediction error seen (plant.inflate: 1), and a dwell ended early
# where a body corner strays 5 cm from the prediction (plant.redecide: 0.05); 60 runs. The
# racecar runs the micromouse mazes twice: cells scaled by its length (0.786 m) and by its turning
# radius (1.44 m, *_wide). The micromouse files come from ../shared/mazes next to this repository.
description: engine plants, both robots, the example and micromouse mazes, three controller variants
save_runs: true
scenarios:
  - ../scenarios/physics/paper_racecar.yaml
  - ../scenarios/physics/slalom_racecar.yaml
  - ../scenarios/physics/stairs_racecar.yaml
  - ../scenarios/physics/dead_end_racecar.yaml
  - ../scenarios/physics/mm_50_racecar.yaml
  - ../scenarios/physics/mm_aamc15_racecar.yaml
  - ../scenarios/physics/mm_zigzag_racecar.yaml
  - ../scenarios/physics/mm_training_racecar.yaml
  - ../scenarios/physics/mm_50_racecar_wide.yaml
  - ../scenarios/physics/mm_aamc15_racecar_wide.yaml
  - ../scenarios/physics/mm_zigzag_racecar_wide.yaml
  - ../scenarios/physics/mm_training_racecar_wide.yaml
  - ../scenarios/physics/paper_husky.yaml
  - ../scenarios/physics/slalom_husky.yaml
  - ../scenarios/physics/stairs_husky.yaml
  - ../scenarios/physics/dead_end_husky.yaml
  - ../scenarios/physics/mm_50_husky.yaml
  - ../scenarios/physics/mm_aamc15_husky.yaml
  - ../scenarios/physics/mm_zigzag_husky.yaml
  - ../scenarios/physics/mm_training_husky.yaml
variants:
  plain: {plant.inflate: 0}
  inflate: {plant.inflate: 1}
  redecide: {plant.redecide: 0.05}
