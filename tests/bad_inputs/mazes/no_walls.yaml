bounds: [0, 0, 4, 3]
walls: []
