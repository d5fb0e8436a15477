name: bad
states: {x: {}}
inputs: {v: {}}
plant: {x: v}
modes: [{name: a, inputs: {v: 1}}]
cost: x**2
terminal: x**2 + v
