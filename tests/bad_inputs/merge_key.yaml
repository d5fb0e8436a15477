base: &base {x: {}}
name: bad
states:
  <<: *base
plant: {x: "1"}
modes: [{name: a}]
cost: x**2
