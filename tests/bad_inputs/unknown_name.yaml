name: bad
states: {x: {}}
plant: {x: y}
modes: [{name: a}]
cost: x**2
