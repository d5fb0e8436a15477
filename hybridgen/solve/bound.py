"""A lower bound of the running cost still to come, for the branch and bound of the trace search.

When the running cost is ``g = c |p - (a, b)|² + r`` with ``p`` the body's pose point, ``c``, ``a``
and ``b`` made of parameters only and ``r`` a sum of terms each a parameter weight times something
never negative (a square, ``cost_to_go``), and the pose point moves at most ``v`` m/s in every mode
(a speed made of parameters only) and no transition moves it, then from a state at distance ``d``
from ``(a, b)`` every trace costs at least ``∫_0^R c max(0, d - v s)² ds`` over the next ``R``
seconds, as long as ``c`` and every weight of ``r`` are >= 0 (checked at run time). The paper's cost
(the squared distance to the goal) is of this form; a cost that is not gets no bound, and the
search is the same as before.
"""

from dataclasses import dataclass

import sympy as sp

__all__ = ["CostBound", "cost_bound"]


@dataclass(frozen=True)
class CostBound:
    """``g >= c |(px, py) - (a, b)|²`` while every ``weights`` >= 0; the pose speed is at most
    ``max(speeds)`` (m/s). All are SymPy expressions of the parameters."""
    c: object
    a: object
    b: object
    weights: tuple
    speeds: tuple


def _nonnegative_weight(term, params):
    """Give the parameter factor of ``term`` when the rest is never negative, else None."""
    weight, rest = sp.Integer(1), sp.Integer(1)
    for factor in sp.Mul.make_args(term):
        if factor.free_symbols <= params:
            weight *= factor
        else:
            rest *= factor
    return weight if rest.is_nonnegative else None


def cost_bound(model, rhs_by_mode):
    """Give the :class:`CostBound` of ``model`` (``rhs_by_mode``: each mode's ``f(x, cf(x))``), or None."""
    if model.body is None:
        return None
    index = {s.name: i for i, s in enumerate(model.states)}
    states = model.state_symbols
    params = set(model.parameter_symbols)
    px, py = (states[index[n]] for n in model.body.pose[:2])
    if any(k in model.body.pose[:2] for tr in model.transitions for k in tr.reset):
        return None  # a transition that moves the pose point: distances do not shrink at speed v
    speeds = []
    for rhs in rhs_by_mode:
        planar = sp.trigsimp(sp.expand(rhs[index[px.name]] ** 2 + rhs[index[py.name]] ** 2))
        if not planar.free_symbols <= params:
            return None
        speeds.append(sp.sqrt(planar))
    inputs = {s for s in model.inputs}
    costs = {sp.expand(model.running_cost(m)) for m in model.modes}
    if len(costs) != 1:  # the cost depends on the mode's inputs: not handled
        return None
    g = costs.pop()
    quadratic, weights = sp.Integer(0), []
    for term in sp.Add.make_args(g):
        # a term of the pose point that is no polynomial in it (cost_to_go(x, y)**2) is one of r's
        if ((term.free_symbols - {px, py}) <= params and term.is_polynomial(px, py)
                and sp.Poly(term, px, py).total_degree() <= 2):
            quadratic += term
            continue
        if term.free_symbols & inputs:
            return None
        weight = _nonnegative_weight(term, params)
        if weight is None:
            return None
        if weight != 1:
            weights.append(weight)
    poly = sp.Poly(quadratic, px, py)
    c = poly.coeff_monomial(px ** 2)
    if c == 0 or sp.simplify(poly.coeff_monomial(py ** 2) - c) != 0 or poly.coeff_monomial(px * py) != 0:
        return None
    a = sp.simplify(-poly.coeff_monomial(px) / (2 * c))
    b = sp.simplify(-poly.coeff_monomial(py) / (2 * c))
    rest = sp.simplify(poly.coeff_monomial(1) - c * (a ** 2 + b ** 2))
    if rest != 0:
        weight = _nonnegative_weight(rest, params) if rest.free_symbols <= params else None
        if weight is None:
            return None
        weights.append(rest)
    return CostBound(c, a, b, tuple(weights), tuple(speeds))
