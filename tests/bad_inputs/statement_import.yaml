name: bad
states: {x: {}}
plant: {x: "import os"}
modes: [{name: a}]
cost: x**2
