name: bad
states: {x: {}}
plant: {x: "((x + 1)**64)**64"}
modes: [{name: a}]
cost: x**2
