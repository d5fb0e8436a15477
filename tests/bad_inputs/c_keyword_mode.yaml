name: bad
states: {x: {}}
plant: {x: "1"}
modes: [{name: while}]
cost: x**2
