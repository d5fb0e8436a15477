name: bad
states: {x: {}}
inputs: {T_LIMIT: {}}
plant: {x: T_LIMIT}
modes: [{name: a, inputs: {T_LIMIT: 1}}]
cost: x**2
