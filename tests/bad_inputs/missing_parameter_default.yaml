name: bad
states: {x: {}}
parameters:
  gain: {unit: 1/s}
plant: {x: gain}
modes: [{name: a}]
cost: x**2
