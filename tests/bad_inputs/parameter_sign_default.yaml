name: bad
states: {x: {}}
parameters:
  gain: {default: 0, sign: positive}
plant: {x: gain}
modes: [{name: a}]
cost: x**2
