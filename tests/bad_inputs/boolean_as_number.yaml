name: bad
states: {x: {}}
parameters: {gain: yes}
plant: {x: gain}
modes: [{name: a}]
cost: x**2
