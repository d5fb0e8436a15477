# Clearpath's Husky of PyBullet (pybullet_data/husky/husky.urdf) as the paper's tracked vehicle: a
# skid-steer robot that turns by the speed difference of its left and right wheels.
#   x' = v cos(theta),  y' = v sin(theta),  theta' = v u
# (x, y) is the midpoint of the four wheel axes (the centre the robot turns about), theta the
# base's yaw.
#
# Measured from the URDF with hybridgen.simulate.engine.measure_robot("husky", pose_joints=(2, 3, 4, 5)):
# the union of the bounding boxes (getAABB) of every link's collision shapes, loaded at the origin
# facing +x: x +-0.5047 m (the chassis box), y +-0.3455 m (the wheels). tests/test_physics.py
# measures it again and compares. Curvatures are the paper's tracked vehicle scaled by 1.442 (this
# body's length over the paper's 0.7 m): u = 2 / 1.442 1/m. The speed is the Husky's own top
# speed, 1 m/s (Clearpath's data sheet), not the paper's 1 m/s scaled to 1.442 m/s: a wheel on
# the ground brakes at most at mu g (mu = 1 in the URDF), and from 1.442 m/s the robot slides
# v^2 / (2 mu g) = 0.106 m after a stop, beyond the 0.072 m margin; from 1 m/s it slides 0.05 m
# (measured: 0.098 and 0.047 m, whatever the motors' force). The scenarios look ahead 1.4 s, the
# paper's 1.43 body lengths.
name: husky
description: PyBullet's Clearpath Husky as a tracked vehicle (u in {-1.387, 0, 1.387}, v in {-1, 0, 1}).

states:
  x:     {unit: m,   description: "centre of the wheel axes, east"}
  y:     {unit: m,   description: "centre of the wheel axes, north"}
  theta: {unit: rad, description: "heading, counter-clockwise from east"}

inputs:
  v: {unit: m/s, description: speed along the heading}
  u: {unit: 1/m, description: curvature}

parameters:
  goal_x: {default: 10.1, unit: m, from_goal: x}
  goal_y: {default: 2.9, unit: m, from_goal: y}
  w_goal: {default: 1, description: weight of the paper's squared distance to the goal}
  w_path: {default: 0, unit: 1/s, description: "weight of the squared cost-to-go (exploring scenarios)"}
  w_tail: {default: 0, description: "weight of the terminal cost: the cost-to-go's running cost still to come"}

plant:
  x: v*cos(theta)
  y: v*sin(theta)
  theta: v*u

body: {pose: [x, y, theta], length: 1.0094, width: 0.6911, rear_offset: 0.5047}

clock: {t_min: 0.1, t_max: 0.4}

invariants: [no_collision]

modes:
  - family: "{v}_{u}"
    values:
      v: {forward: 1.0, reverse: -1.0}
      u: {left: 1.387, straight: 0, right: -1.387}
  - name: stop
    inputs: {v: 0, u: 0}

safe_mode: stop

transitions:
  - {from: "forward_*", to: ["forward_*", stop]}
  - {from: "reverse_*", to: ["reverse_*", stop]}
  - {from: stop, to: "*"}

# the paper's cost; exploring scenarios weight the cost-to-go, read 0.25 m ahead of the centre, so
# that the front half follows the path round corners
cost: w_goal*((x - goal_x)**2 + (y - goal_y)**2) + w_path*cost_to_go(x + 0.25*cos(theta), y + 0.25*sin(theta))**2

# terminal cost phi(x(H)) (off by default, w_tail = 0): the running cost w_path*c^2 still to come
# if the robot went on along the cost-to-go c at its top speed, 1 m/s (see tracked_car.yaml)
terminal: w_tail*w_path*cost_to_go(x + 0.25*cos(theta), y + 0.25*sin(theta))**3/3
