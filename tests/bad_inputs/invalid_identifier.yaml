name: bad
states: {x-y: {}}
plant: {x-y: "1"}
modes: [{name: a}]
cost: 1
