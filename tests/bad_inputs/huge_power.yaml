name: bad
states: {x: {}}
plant: {x: "9**9**9"}
modes: [{name: a}]
cost: x**2
