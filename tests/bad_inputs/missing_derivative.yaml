name: bad
states: {x: {}, y: {}}
plant:
  x: "1"
modes: [{name: a}]
cost: x**2
