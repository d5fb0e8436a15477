name: bad
states: {x: {}}
plant: {x: ".nan"}
modes: [{name: a}]
cost: .nan
