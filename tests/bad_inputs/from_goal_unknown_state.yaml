name: bad
states: {x: {}}
parameters: {target: {default: 1, from_goal: z}}
plant: {x: target - x}
modes: [{name: a}]
cost: x**2
