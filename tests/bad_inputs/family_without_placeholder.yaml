name: bad
states: {x: {}}
inputs: {v: {}}
plant: {x: v}
modes:
  - family: drive
    values:
      v: {slow: 1, fast: 2}
cost: x**2
