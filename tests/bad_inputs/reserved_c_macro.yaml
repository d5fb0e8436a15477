name: bad
states: {x: {}, NULL: {}}
plant: {x: "1", NULL: "1"}
modes: [{name: a}]
cost: x**2
