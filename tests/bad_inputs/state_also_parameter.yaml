name: bad
states: {x: {}}
parameters: {x: 1}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
