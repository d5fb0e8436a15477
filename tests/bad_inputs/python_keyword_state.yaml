name: bad
states: {lambda: {}}
plant: {lambda: "1"}
modes: [{name: a}]
cost: 1
