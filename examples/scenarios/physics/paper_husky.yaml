# The paper's first simulation on a robot that is not the model: PyBullet's Clearpath Husky (skid
# steer), driven by the supervisor through its four wheel motors, in the paper's maze scaled by
# 1.442 (the Husky's 1.0094 m length over the paper car's 0.7 m, so corridor width over robot
# length is the paper's). Start and goal are the paper's scaled; the start is the paper car's
# centre (0.95, 0.8), as the Husky's pose point is its centre.
model: ../../models/husky.yaml
maze: {file: ../../mazes/paper.yaml, scale: 1.442}
start: {x: 1.37, y: 1.154, theta: 0.0, mode: stop}
goal: {x: 10.094, y: 2.884, tolerance: 0.36}
controller: {horizon: 1.4, t_min: 0.1, t_max: 0.4}
limits: {time: 60}
safety: 0.072          # m: the paper's 0.05 scaled (covers the walls' half thickness); 0.172, with the Husky's coast, reached fewer goals (README)
plant: {file: husky.plant.yaml}   # the robot, its motors and its measured state
