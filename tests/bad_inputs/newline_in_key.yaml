name: bad
states:
  "x\ny": {}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
