name: bad
states: {x: {}}
plant: {x: "1"}
modes: [{name: a}]
transitions: [{from: a, to: b}]
cost: x**2
