name: bad
states: {x: {}}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
solver: rk45
