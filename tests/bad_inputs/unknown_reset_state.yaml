name: bad
states: {x: {}}
plant: {x: "1"}
modes: [{name: a}, {name: b}]
transitions:
  - {from: a, to: b, reset: {z: 0}}
cost: x**2
