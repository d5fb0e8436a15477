description: only bounds
bounds: [0, 0, 4, 3]
