# The MIT RACECAR of PyBullet (pybullet_data/racecar/racecar.urdf) as the paper's wheeled car:
# Ackermann steering, the curvature u a state and its rate du the control.
#   x' = v cos(theta),  y' = v sin(theta),  theta' = v u,  u' = du
# (x, y) is the midpoint of the rear wheels' axes (the rear axle), theta the base's yaw.
#
# Measured from the URDF with hybridgen.simulate.engine.measure_robot("racecar", pose_joints=(2, 3),
# steer=(4, 6)): the union of the bounding boxes (getAABB) of every link's collision shapes, with the
# steering hinges at 0 and at both limits (+-1 rad, so the steered front wheels are inside), loaded
# at the origin facing +x: x from -0.052 m (the rear wheels) to 0.4065 m (the front camera), y
# +-0.169 m (the front wheels steered out). tests/test_physics.py measures it again and compares.
# The chassis mesh is visual only: it has no collision shape, and only collision shapes touch walls.
# Wheelbase 0.325 m (rear axle to steering hinges), steering limit +-1 rad. In the engine the
# racecar turns less than tan(steering) / wheelbase says (both hinges steer alike, no Ackermann, and
# the front wheels slip): driven in steady circles at 0.655 m/s (tests/test_physics.py repeats it)
# its curvature is tan(a) / (0.325 + 0.2 a^2) for a steering angle a (rad), which the scenario's
# plant block reads as the state u; its largest curvature, at a = 1 rad, is 2.97 1/m. The model
# keeps |u| <= 2.5 (a = 0.89 rad). The speed is a parameter, by default the paper's 1 m/s scaled
# by 0.655 (this body's length over the paper's 0.7 m); it is declared positive, so the steering
# modes keep their closed (Fresnel) flows at any speed a scenario sets. The steering rate
# du = 6 1/(m s) reaches full lock in 0.42 s.
name: racecar
description: PyBullet's MIT RACECAR as a wheeled car (u in [-2.5, 2.5], du in {-6, 0, 6}, v in {-speed, 0, speed}).

states:
  x:     {unit: m,   description: "rear-axle centre, east"}
  y:     {unit: m,   description: "rear-axle centre, north"}
  theta: {unit: rad, description: "heading, counter-clockwise from east"}
  u:     {unit: 1/m, description: "curvature the steering angle gives (measured, see above)"}

inputs:
  v:  {unit: m/s}
  du: {unit: 1/(m s), description: steering rate}

parameters:
  goal_x: {default: 4.6, unit: m, from_goal: x}
  goal_y: {default: 1.3, unit: m, from_goal: y}
  w_goal: {default: 1, description: weight of the paper's squared distance to the goal}
  w_path: {default: 0, unit: 1/s, description: "weight of the squared cost-to-go (exploring scenarios)"}
  speed: {default: 0.655, unit: m/s, sign: positive, description: "top speed, forward and reverse"}
  w_tail: {default: 0, description: "weight of the terminal cost: the cost-to-go's running cost still to come"}

plant:
  x: v*cos(theta)
  y: v*sin(theta)
  theta: v*u
  u: du

body: {pose: [x, y, theta], length: 0.4585, width: 0.3383, rear_offset: 0.052}

clock: {t_min: 0.1, t_max: 0.4}

invariants: [no_collision]

modes:
  - family: "{du}_{v}"
    values:
      du:
        steer_left:
          value: 6
          invariants: [{expr: "u <= 2.5", forced: "hold_{v}"}]
        hold: 0
        steer_right:
          value: -6
          invariants: [{expr: "u >= -2.5", forced: "hold_{v}"}]
      v: {fwd: speed, stop: 0, rev: -speed}

safe_mode: hold_stop

transitions:
  - {from: "*_fwd", to: ["*_fwd", "*_stop"]}
  - {from: "*_rev", to: ["*_rev", "*_stop"]}
  - {from: "*_stop", to: "*"}

# the paper's cost by default; exploring scenarios weight the cost-to-go, read at the body's centre
# (0.177 m ahead of the rear axle: length / 2 - rear_offset)
cost: w_goal*((x - goal_x)**2 + (y - goal_y)**2) + w_path*cost_to_go(x + 0.177*cos(theta), y + 0.177*sin(theta))**2

# terminal cost phi(x(H)) (off by default, w_tail = 0): the running cost w_path*c^2 still to come
# if the robot went on along the cost-to-go c at its top speed (see tracked_car.yaml)
terminal: w_tail*w_path*cost_to_go(x + 0.177*cos(theta), y + 0.177*sin(theta))**3/(3*speed)
