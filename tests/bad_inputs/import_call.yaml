name: bad
states: {x: {}}
plant: {x: "__import__(\"os\").system(\"echo pwned\")"}
modes: [{name: a}]
cost: x**2
