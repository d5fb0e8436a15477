name: bad
states: {x: {}}
plant: {x: "1"}
modes:
  - {name: a, invariants: [{expr: "x <= 1", forced: 2}]}
  - {name: b}
cost: x**2
