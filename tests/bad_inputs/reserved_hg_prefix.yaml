name: bad
states: {x: {}}
parameters: {hg_gain: 1}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
