name: bad
states: {x: {}}
plant: {x: "x < 1"}
modes: [{name: a}]
cost: x**2
