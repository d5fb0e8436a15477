name: bad
states: {x: {}}
plant: {x: "__builtins__"}
modes: [{name: a}]
cost: x**2
