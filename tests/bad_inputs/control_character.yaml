name: bad
states: {x: {}}
