# The steering wheel of the paper's Figure 1, with a second forced transition on the same limit:
# phi <= pi/4 and 2*phi <= pi/2 fail together, forcing both STOP and TWL.
name: steering
states: {phi: {unit: rad}}
inputs: {rate: {unit: rad/s}}
plant: {phi: rate}
modes:
  - name: TWL
    inputs: {rate: -0.01}
  - name: STOP
    inputs: {rate: 0}
  - name: TWR
    inputs: {rate: 0.01}
    invariants:
      - {expr: "phi <= pi/4", forced: STOP}
      - {expr: "2*phi <= pi/2", forced: TWL}
transitions: [{from: "*", to: "*"}]
cost: phi**2
