name: bad
states: {x: {}, BAD_OK: {}}
plant: {x: "1", BAD_OK: "1"}
modes: [{name: a}]
cost: x**2
