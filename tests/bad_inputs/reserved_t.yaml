name: bad
states: {t: {}}
plant: {t: "1"}
modes: [{name: a}]
cost: 1
