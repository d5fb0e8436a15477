name: car
states: {x: {unit: m}, y: {unit: m}, theta: {unit: rad}}
inputs: {v: {unit: m/s}, u: {unit: 1/m}}
plant: {x: v*cos(theta), y: v*sin(theta), theta: v*u}
modes:
  - {name: forward, inputs: {v: 1, u: 0, w: 2}}
cost: x**2
