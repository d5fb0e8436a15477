# The paper's wheeled car (section 5): the curvature u is a state limited to [-3, 3] and the
# control is its rate du in {-5, 0, 5}.
#   x' = v cos(theta),  y' = v sin(theta),  theta' = v u,  u' = du
# Steering modes have theta quadratic in t, so x and y are Fresnel integrals.
name: wheeled_car
description: Wheeled car of the paper's maze demo (u in [-3, 3], du in {-5, 0, 5}, v in {-1, 0, 1}).

states:
  x:     {unit: m}
  y:     {unit: m}
  theta: {unit: rad}
  u:     {unit: 1/m, description: curvature set by the steering wheel}

inputs:
  v:  {unit: m/s}
  du: {unit: 1/(m s), description: steering rate}

parameters:
  goal_x: {default: 7, unit: m, from_goal: x}
  goal_y: {default: 2, unit: m, from_goal: y}
  w_goal: {default: 1, description: weight of the paper's squared distance to the goal}
  w_path: {default: 0, unit: 1/s, description: "weight of the squared cost-to-go (exploring scenarios)"}
  w_tail: {default: 0, description: "weight of the terminal cost: the cost-to-go's running cost still to come"}

plant:
  x: v*cos(theta)
  y: v*sin(theta)
  theta: v*u
  u: du

body: {pose: [x, y, theta], length: 0.7, width: 0.4, rear_offset: 0.2}

clock: {t_min: 0.1, t_max: 0.4}

invariants: [no_collision]

modes:
  - family: "{du}_{v}"        # 3 x 3 = 9 modes
    values:
      du:
        steer_left:           # reaching u = 3 forces the hold mode of the same speed
          value: 5
          invariants: [{expr: "u <= 3", forced: "hold_{v}"}]
        hold: 0
        steer_right:
          value: -5
          invariants: [{expr: "u >= -3", forced: "hold_{v}"}]
      v: {fwd: 1, stop: 0, rev: -1}

safe_mode: hold_stop

transitions:
  - {from: "*_fwd", to: ["*_fwd", "*_stop"]}
  - {from: "*_rev", to: ["*_rev", "*_stop"]}     # reverse only after a full stop
  - {from: "*_stop", to: "*"}

# the paper's cost by default; exploring scenarios weight the run-time cost-to-go instead, read at
# the body's centre (0.15 m ahead of the rear axle: length / 2 - rear_offset): following it with the
# rear axle alone cuts corners, and in 1.2 m cells the front then wedges against the wall
cost: w_goal*((x - goal_x)**2 + (y - goal_y)**2) + w_path*cost_to_go(x + 0.15*cos(theta), y + 0.15*sin(theta))**2

# terminal cost phi(x(H)), added to a trace that reaches the horizon: the running cost w_path*c^2
# still to come after it if the car went on along the cost-to-go c at 1 m/s, the integral of
# w_path*(c - s)^2 over s from 0 to c (the paper's J has none: w_tail = 0 leaves it out). It lets a
# manoeuvre that backs away now to end nearer win over waiting where the car is.
terminal: w_tail*w_path*cost_to_go(x + 0.15*cos(theta), y + 0.15*sin(theta))**3/3
