name: bad
states: {x: {}}
plant: {x: "sqrt(-1) * x"}
modes: [{name: a}]
cost: x**2
