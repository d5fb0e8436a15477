name: car
states: {x: {unit: m}, y: {unit: m}, theta: {unit: rad}}
inputs: {v: {unit: m/s}, u: {unit: 1/m}}
plant: {x: v*cos(theta), y: v*sin(theta), theta: v*u}
body: {pose: [x, y, theta], length: 1e999, width: 0.4}
modes:
  - {name: forward, inputs: {v: 1, u: 0}}
  - {name: stop, inputs: {v: 0, u: 0}}
cost: x**2
