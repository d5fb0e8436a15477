name: bad
states: {x: {}}
plant: {x: "x +"}
modes: [{name: a}]
cost: x**2
