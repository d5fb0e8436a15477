name: bad
states: {x: {}}
plant: {x: "1if x else 2"}
modes: [{name: a}]
cost: x**2
