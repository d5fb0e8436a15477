# 50 seeded noisy runs of each car in each example maze: the plant has a 5 % speed error (drawn
# per run), heading and position random walks and a 10 ms actuator delay; the supervisor keeps
# 8 cm from the walls. RELIABILITY.md is this sweep's summary.
description: noisy plant, 50 seeds per scenario
save_runs: true
scenarios:
  - ../scenarios/paper_tracked.yaml
  - ../scenarios/paper_wheeled.yaml
  - ../scenarios/slalom_tracked.yaml
  - ../scenarios/slalom_wheeled.yaml
  - ../scenarios/stairs_tracked.yaml
  - ../scenarios/stairs_wheeled.yaml
  - ../scenarios/dead_end_tracked.yaml
  - ../scenarios/dead_end_wheeled.yaml
grid:
  noise.seed: {range: [0, 50]}
  noise.heading: [0.05]
  noise.position: [0.01]
  noise.speed: [0.05]
  noise.delay: [0.01]
  safety: [0.08]
