name: bad
states: {x: {}}
plant: {x: "1e308 * 10 + x"}
modes: [{name: a}]
cost: x**2
