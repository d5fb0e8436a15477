name: bad
states: {x: {}}
plant: {x: "1"}
modes:
  - {name: a, invariants: ["1 <= 2"]}
cost: x**2
