# A valid tracked car, referenced by the malformed scenarios (each has one mistake).
name: car
states: {x: {unit: m}, y: {unit: m}, theta: {unit: rad}}
inputs: {v: {unit: m/s}, u: {unit: 1/m}}
parameters:
  goal_x: {default: 3, unit: m, from_goal: x}
  goal_y: {default: 2, unit: m, from_goal: y}
  v_max: {default: 1, unit: m/s, sign: positive}
plant: {x: v*cos(theta), y: v*sin(theta), theta: v*u}
body: {pose: [x, y, theta], length: 0.7, width: 0.4, rear_offset: 0.2}
clock: {t_min: 0.1, t_max: 0.4}
invariants: [no_collision]
modes:
  - family: "{v}_{u}"
    values:
      v: {forward: v_max, reverse: -v_max}
      u: {left: 2, straight: 0, right: -2}
  - {name: stop, inputs: {v: 0, u: 0}}
safe_mode: stop
transitions:
  - {from: "forward_*", to: ["forward_*", stop]}
  - {from: "reverse_*", to: ["reverse_*", stop]}
  - {from: stop, to: "*"}
cost: (x - goal_x)**2 + (y - goal_y)**2
