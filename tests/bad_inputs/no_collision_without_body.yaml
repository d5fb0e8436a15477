name: bad
states: {x: {}}
plant: {x: "1"}
invariants: [no_collision]
modes: [{name: a}]
cost: x**2
