# The paper's Figure 1: a steering wheel turned left, held, or turned right at a limited rate,
# never beyond +-pi/4. Reaching a limit forces the STOP mode.
name: steering_wheel
description: Steering hybrid system of the paper's Figure 1 (phi' in {-0.01, 0, 0.01} rad/s).

states:
  phi: {unit: rad, description: steering wheel angle}

inputs:
  rate: {unit: rad/s}

parameters:
  target: {default: 0.5, unit: rad, description: angle to track}

plant:
  phi: rate

clock: {t_min: 1, t_max: 8}

modes:
  - name: TWL
    inputs: {rate: -0.01}
    invariants: [{expr: "phi >= -pi/4", forced: STOP}]
  - name: STOP
    inputs: {rate: 0}
  - name: TWR
    inputs: {rate: 0.01}
    invariants: [{expr: "phi <= pi/4", forced: STOP}]

safe_mode: STOP

transitions:
  - {from: "*", to: "*"}

cost: (phi - target)**2
