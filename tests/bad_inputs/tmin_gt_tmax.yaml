name: bad
states: {x: {}}
plant: {x: "1"}
clock: {t_min: 0.5, t_max: 0.1}
modes: [{name: a}]
cost: x**2
