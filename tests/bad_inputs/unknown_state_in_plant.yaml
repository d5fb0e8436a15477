name: bad
states: {x: {}}
plant:
  x: "1"
  z: "2"
modes: [{name: a}]
cost: x**2
