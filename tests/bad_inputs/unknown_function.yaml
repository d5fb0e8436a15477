name: bad
states: {x: {}}
plant: {x: "erf(x)"}
modes: [{name: a}]
cost: x**2
