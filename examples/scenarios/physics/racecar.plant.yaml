# PyBullet's MIT RACECAR as the plant of examples/models/racecar.yaml: the low-level controllers
# the modes command and how the model's state is measured (README, "Real robots").
engine: pybullet
robot: racecar        # pybullet_data/racecar/racecar.urdf
rate: 240             # engine steps per second
walls: {height: 0.3, thickness: 0.02}   # m; each box exactly as long as its wall segment
pose: [2, 3]          # (x, y) is the midpoint of the rear wheels (joints 2, 3)
motors:               # the low-level controllers the modes command
  # Both track the reference (the mode's flow from the state the dwell began at) with feedback on
  # the measured pose (Kanayama's law): the speed v_c = v cos(e_heading) + 2 e_along (m/s) and
  # the curvature c = u + 16 e_across + 6 sign(v) sin(e_heading) (1/m; tanh(50 v) is the sign),
  # held to the model's |u| <= 2.5.
  # Rear wheels, rad/s: v_c over the wheel radius 0.05 m, and 4.8 % more per (1/m)^2 of
  # curvature, which the racecar loses to scrub in a turn (steady circles, tests/test_physics.py).
  # The front wheels roll free: driven as well, they weaken the steering (1.6 1/m where 2 is asked)
  - {joints: [2, 3], velocity: "(v*cos(e_heading) + 2*e_along)*(1 + 0.048*u**2) / 0.05", force: 20}
  # Steering hinges, rad: the angle that gives curvature c in the engine (the inverse, to 2 %, of
  # the measurement below), rate limited to 4 rad/s
  - joints: [4, 6]
    position: "atan(min(2.5, max(-2.5, u + 16*e_across + 6*tanh(50*v)*sin(e_heading)))*(0.325 + 0.027*min(2.5, max(-2.5, u + 16*e_across + 6*tanh(50*v)*sin(e_heading)))**2))"
    max_velocity: 4
    force: 10
states:               # the states besides the pose, from joint angles q<j> (rad) and speeds w<j> (rad/s)
  u: "tan((q4 + q6)/2) / (0.325 + 0.2*((q4 + q6)/2)**2)"   # curvature the steering angle gives
