name: bad
states: {x: {}}
plant: {x: "1"}
modes: {a: {}}
cost: x**2
