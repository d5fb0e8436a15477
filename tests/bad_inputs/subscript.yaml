name: bad
states: {x: {}}
plant: {x: "x[0]"}
modes: [{name: a}]
cost: x**2
