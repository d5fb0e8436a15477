# The paper's tracked vehicle (section 5): a car that steers by its tracks, u in {-2, 0, 2}.
#   x' = v cos(theta),  y' = v sin(theta),  theta' = v u
# (x, y) is the centre of the rear axle; the body is the paper's 0.7 m x 0.4 m rectangle.
name: tracked_car
description: Tracked vehicle of the paper's maze demo (curvature u in {-2, 0, 2}, v in {-1, 0, 1}).

states:
  x:     {unit: m,   description: "rear-axle centre, east"}
  y:     {unit: m,   description: "rear-axle centre, north"}
  theta: {unit: rad, description: "heading, counter-clockwise from east"}

inputs:                       # what each control function cf_i(x) sets
  v: {unit: m/s, description: speed along the heading}
  u: {unit: 1/m, description: curvature (turn rate per metre)}

parameters:                   # defaults; a scenario may override them
  goal_x: {default: 7, unit: m, from_goal: x}
  goal_y: {default: 2, unit: m, from_goal: y}
  w_goal: {default: 1, description: weight of the paper's squared distance to the goal}
  w_path: {default: 0, unit: 1/s, description: "weight of the squared cost-to-go (exploring scenarios)"}
  w_tail: {default: 0, description: "weight of the terminal cost: the cost-to-go's running cost still to come"}

plant:                        # x' = f(x, u)
  x: v*cos(theta)
  y: v*sin(theta)
  theta: v*u

body:                         # the rectangle that must cross no wall
  pose: [x, y, theta]
  length: 0.7
  width: 0.4
  rear_offset: 0.2

clock: {t_min: 0.1, t_max: 0.4}   # dwell bounds, seconds

invariants:                   # shared by every mode
  - no_collision

modes:
  - family: "{v}_{u}"         # a product of control values: 2 x 3 modes
    values:
      v: {forward: 1, reverse: -1}
      u: {left: 2, straight: 0, right: -2}
  - name: stop
    inputs: {v: 0, u: 0}

safe_mode: stop               # entered when no trace exists

transitions:                  # delta; self transitions are implicit
  - {from: "forward_*", to: ["forward_*", stop]}
  - {from: "reverse_*", to: ["reverse_*", stop]}   # no direct forward <-> reverse
  - {from: stop, to: "*"}

# running cost g(x, u): the paper's squared distance to the goal; exploring scenarios set w_goal = 0
# and w_path = 1 to follow cost_to_go, the run-time shortest-path distance over the walls seen, read
# at the body's centre (0.15 m ahead of the rear axle: length / 2 - rear_offset) so that the whole
# rectangle, not the rear axle alone, follows the path round corners.
cost: w_goal*((x - goal_x)**2 + (y - goal_y)**2) + w_path*cost_to_go(x + 0.15*cos(theta), y + 0.15*sin(theta))**2

# terminal cost phi(x(H)), added to a trace that reaches the horizon: the running cost w_path*c^2
# still to come after it if the car went on along the cost-to-go c at 1 m/s, the integral of
# w_path*(c - s)^2 over s from 0 to c (the paper's J has none: w_tail = 0 leaves it out). It lets a
# manoeuvre that backs away now to end nearer win over waiting where the car is.
terminal: w_tail*w_path*cost_to_go(x + 0.15*cos(theta), y + 0.15*sin(theta))**3/3
