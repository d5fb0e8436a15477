name: bad
states: {x: {}}
plant: {x: "1"}
modes:
  - {name: a, invariants: ["0 <= x <= 1"]}
cost: x**2
