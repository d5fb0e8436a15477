name: bad
states:
  x: {unit: [m, s]}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
