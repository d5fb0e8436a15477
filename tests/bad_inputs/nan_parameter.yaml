name: bad
states: {x: {}}
parameters:
  gain: {default: .NaN}
plant: {x: gain}
modes: [{name: a}]
cost: x**2
