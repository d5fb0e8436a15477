name: bad
states: {x: {}}
plant: {x: "y = 1"}
modes: [{name: a}]
cost: x**2
