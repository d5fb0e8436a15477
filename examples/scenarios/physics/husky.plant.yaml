# PyBullet's Clearpath Husky as the plant of examples/models/husky.yaml: the low-level controllers
# the modes command (README, "Real robots").
engine: pybullet
robot: husky          # pybullet_data/husky/husky.urdf
rate: 240
walls: {height: 0.5, thickness: 0.02}
pose: [2, 3, 4, 5]    # (x, y) is the midpoint of the four wheels
motors:
  # Each side's wheels are a velocity motor (rad/s = track speed / wheel radius 0.17775 m). The
  # track speeds are v_c -+ 0.77 w_c: a skid-steer robot turns less than its 0.571 m track says,
  # and at 1 m/s it drives the model's curvature 1.387 1/m (1.34 measured) at an effective half
  # track of 0.77 m (steady circles; tests/test_physics.py repeats it). v_c and w_c track the
  # reference (Kanayama's law, the error terms read the measured pose):
  #   v_c = v cos(e_heading) + 3 e_along                  (m/s)
  #   w_c = v u + 8 v e_across + 12 sin(e_heading)        (rad/s; the heading term keeps its sign in reverse)
  # Fed forward only (plant.track: false) the skid-steer's yaw lags 0.33 rad 0.4 s into a turn;
  # tracked, 0.04 rad.
  - {joints: [2, 4], velocity: "(v*cos(e_heading) + 3*e_along - 0.77*(v*u + 8*v*e_across + 12*sin(e_heading)))/0.17775", force: 60}   # left
  - {joints: [3, 5], velocity: "(v*cos(e_heading) + 3*e_along + 0.77*(v*u + 8*v*e_across + 12*sin(e_heading)))/0.17775", force: 60}   # right
