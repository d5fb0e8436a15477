name: bad
states: {x: {}}
plant: {x: "1e999 * x"}
modes: [{name: a}]
cost: x**2
