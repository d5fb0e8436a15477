name: bad
states: {x: {}}
plant: {x: 'f"{x}"'}
modes: [{name: a}]
cost: x**2
