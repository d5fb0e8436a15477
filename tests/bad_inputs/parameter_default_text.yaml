name: bad
states: {x: {}}
parameters:
  gain: {default: fast}
plant: {x: gain}
modes: [{name: a}]
cost: x**2
