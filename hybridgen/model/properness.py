"""Properness of a controlled hybrid system: every forced transition unique and landing safely.

The paper asks the modeller to make the CHS *proper*: when an invariant of mode q fails, at most
one transition may be enabled. hybridgen checks, for the scalar invariants with a forced
transition, that (1) two invariants of one mode with different forced targets cannot fail at the
same state, and (2) the forced target's scalar invariants hold on the boundary where it is
entered (sampled over the boundary). Hard constraints (``no_collision`` and invariants without
a forced transition) end the dwell; the supervisor then chooses among the enabled successors or
cuts the trace as blocked, so they are not forced transitions.
"""

import itertools

import numpy as np
import sympy as sp

__all__ = ["check_model"]

SAMPLES = 200


def check_model(model, seed=0):
    """Give a list of findings (strings); empty when the model is proper."""
    rng = np.random.default_rng(seed)
    findings = []
    defaults = {p.symbol: p.default for p in model.parameters}
    states = model.state_symbols
    for mode in model.modes:
        forced = [inv for inv in mode.invariants if inv.forced and not inv.is_collision]
        for a, b in itertools.combinations(forced, 2):
            if a.forced == b.forced:
                continue
            both = sp.solve([sp.sympify(a.margin).subs(defaults), sp.sympify(b.margin).subs(defaults)],
                            states, dict=True)
            if both or _simultaneous(a, b, defaults, states, rng):
                findings.append(f"mode {mode.name}: not proper: where '{a.name}' and '{b.name}' fail together, "
                                f"both {a.forced} and {b.forced} are forced")
        for inv in forced:
            target = model.mode(inv.forced)
            bad = _lands_badly(inv, target, defaults, states, rng)
            if bad:
                findings.append(f"mode {mode.name}: the forced transition to {target.name} when '{inv.name}' "
                                f"fails lands where {target.name}'s invariant '{bad}' is false")
    return findings


def _boundary_points(margin, states, defaults, rng):
    """Sample states on {margin = 0}: solve for one state symbol, draw the others."""
    margin = sp.sympify(margin).subs(defaults)
    free = [s for s in states if s in margin.free_symbols]
    if not free:
        return []
    pivot = free[0]
    try:
        roots = sp.solve(margin, pivot)
    except NotImplementedError:
        return []
    points = []
    for _ in range(SAMPLES):
        point = {s: float(rng.uniform(-10, 10)) for s in states if s != pivot}
        for r in roots:
            value = complex(sp.sympify(r).subs(point))
            if abs(value.imag) < 1e-12:
                points.append({**point, pivot: value.real})
    return points


def _lands_badly(inv, target, defaults, states, rng):
    for point in _boundary_points(inv.margin, states, defaults, rng):
        for tinv in target.invariants:
            if tinv.is_collision:
                continue
            if float(sp.sympify(tinv.margin).subs(defaults).subs(point)) < -1e-9:
                return tinv.name
    return None


def _simultaneous(a, b, defaults, states, rng):
    fb = sp.lambdify(states, sp.sympify(b.margin).subs(defaults))
    for point in _boundary_points(a.margin, states, defaults, rng):
        if abs(fb(*[point[s] for s in states])) < 1e-9:
            return True
    return False
