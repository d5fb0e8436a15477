name: bad
states: {x: {}}
plant: {x: "log(0) + x"}
modes: [{name: a}]
cost: x**2
