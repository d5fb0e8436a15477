name: bad
states: {x: {}}
plant: {x: "min(x, acos(2))"}
modes: [{name: a}]
cost: x**2
