# The paper's Figure 1: the steering wheel tracks a target angle beyond its +-pi/4 limits, so the
# turning modes end in forced transitions to STOP at +pi/4 and later at -pi/4.
model: ../models/steering_wheel.yaml
start: {phi: 0.0, mode: STOP}
goal: {phi: -0.5, tolerance: 0.005, after: 270}   # counts only after t = 270 s
parameters: {target: 1.2}
controller: {horizon: 10, t_min: 1, t_max: 8}
schedule:
  - {t: 100, parameters: {target: -1.2}}
  - {t: 270, parameters: {target: -0.5}}
limits: {time: 400}
