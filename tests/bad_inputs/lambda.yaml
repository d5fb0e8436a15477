name: bad
states: {x: {}}
plant: {x: "lambda: 1"}
modes: [{name: a}]
cost: x**2
