# the model it names is malformed: the error points into that file
model: ../unknown_mode.yaml
start: {x: 0.8}
goal: {x: 3}
