name: !!python/object/apply:os.system ["echo pwned"]
states: {x: {}}
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
