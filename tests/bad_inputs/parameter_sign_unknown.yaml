name: bad
states: {x: {}}
parameters: {gain: {default: 1, sign: upward}}
plant: {x: gain}
modes: [{name: a}]
cost: x**2
