name: bad
states: {x: {}}
plant: {x: "x.real"}
modes: [{name: a}]
cost: x**2
