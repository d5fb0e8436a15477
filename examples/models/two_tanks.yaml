# Two tanks in cascade (the paper's other kind of example): the inflow valve is open or shut,
# water drains through orifices, h' = q - k sqrt(h). SymPy finds no explicit h(t), so hybridgen
# falls back to a generated fixed-step integrator in C.
name: two_tanks
description: Cascade of two tanks with an on/off inflow valve (Torricelli outflow).

states:
  h1: {unit: m, description: level of the upper tank}
  h2: {unit: m, description: level of the lower tank}

inputs:
  q: {unit: m/s, description: inflow (per unit area)}

parameters:
  k1: {default: 0.5, unit: m^0.5/s}
  k2: {default: 0.4, unit: m^0.5/s}
  level: {default: 0.6, unit: m, description: target level of the lower tank}

plant:
  h1: q - k1*sqrt(h1)
  h2: k1*sqrt(h1) - k2*sqrt(h2)

clock: {t_min: 0.5, t_max: 4}
numeric: {max_step: 0.005}

invariants:
  - "h1 >= 0.01"
  - "h2 >= 0.01"
  - "h1 <= 2"

modes:
  - name: open
    inputs: {q: 0.6}
  - name: shut
    inputs: {q: 0}

safe_mode: shut

transitions:
  - {from: "*", to: "*"}

cost: (h2 - level)**2
