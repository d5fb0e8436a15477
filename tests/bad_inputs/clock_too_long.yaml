name: bad
states: {x: {}}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
clock: {t_min: 0.1, t_max: 1.0e7}
