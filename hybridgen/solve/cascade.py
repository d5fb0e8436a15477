"""Solve each mode of a model symbolically: closed-form flows, margins, rate bounds, segment costs.

The plant ``x' = f(x, cf_i(x))`` of a mode is solved as a cascade: a state whose derivative
depends only on states already solved is the integral of a known function of time. The integrals
hybridgen knows in closed form are polynomials, ``cos``/``sin`` of a linear phase (written with
``sinc`` so they stay accurate as the rate goes to 0), ``cos``/``sin`` of a quadratic phase (Fresnel
integrals) and polynomial-times-exponential terms. A state that depends on itself linearly with a
constant rate is solved with an integrating factor. Anything else falls back to a generated
fixed-step Runge-Kutta integrator in C.
"""

from dataclasses import dataclass

import sympy as sp

from hybridgen.model.system import TIME

__all__ = ["ModeSolution", "Solution", "solve_model", "integrate_from_zero"]

_S = sp.Dummy("s", real=True)


@dataclass(frozen=True)
class ModeSolution:
    """What hybridgen knows of one mode.

    Attributes
    ----------
    mode : Mode
    rhs : tuple of sympy.Expr
        ``x' = f(x, cf(x))`` per state, in the state and parameter symbols.
    flow : tuple of sympy.Expr or None
        The state after dwelling ``t`` seconds, in the initial state (the state symbols), the
        parameters and ``t``; None where a numeric integrator is used.
    margins : tuple of (Invariant, sympy.Expr or None)
        Each invariant with its margin (>= 0 holds); None marks ``no_collision``.
    rates : tuple of sympy.Expr
        Per invariant, a bound on ``|d margin / dt|`` as a function of the state: for scalar
        invariants ``|grad(m) . f|``, for ``no_collision`` the fastest body point's speed (m/s).
    sweep_accel : sympy.Expr or None
        With a body: a bound on the acceleration of every body point (m/s²) as a function of the
        state, ``|p''| + R (theta'² + |theta''|)``; it bounds how far the body strays from the
        straight-line blend of its poses at two times.
    running_cost : sympy.Expr
        ``g(x, cf(x))`` in the state and parameter symbols.
    cost_integral : sympy.Expr or None
        ``∫_0^t g(flow(s)) ds`` in closed form, or None where Gauss-Legendre quadrature is used.
    """
    mode: object
    rhs: tuple
    flow: object
    margins: tuple
    rates: tuple
    sweep_accel: object
    running_cost: object
    cost_integral: object

    @property
    def method(self):
        return "closed form" if self.flow is not None else "numeric (RK4)"

    @property
    def cost_method(self):
        if self.flow is None:
            return "integrated with the flow (RK4)"
        return "closed form" if self.cost_integral is not None else "Gauss-Legendre quadrature"


@dataclass(frozen=True)
class Solution:
    """The solved model: one :class:`ModeSolution` per mode, in mode order."""
    model: object
    modes: tuple

    def notes(self):
        """Give one line per mode saying how its flow and cost are computed."""
        out = []
        for ms in self.modes:
            out.append(f"{ms.mode.name}: flow {ms.method}, cost {ms.cost_method}")
        return out


def solve_model(model):
    """Solve every mode of ``model``; returns a :class:`Solution`."""
    return Solution(model, tuple(_solve_mode(model, mode) for mode in model.modes))


def _solve_mode(model, mode):
    rhs = model.rhs(mode)
    states = model.state_symbols
    flow = _cascade(rhs, states)
    g = model.running_cost(mode)
    margins, rates = [], []
    for inv in mode.invariants:
        if inv.is_collision:
            margins.append((inv, None))
            rates.append(_body_speed(model, rhs))
        else:
            m = sp.sympify(inv.margin)
            rate = sum(sp.diff(m, s) * f for s, f in zip(states, rhs))
            margins.append((inv, m))
            rates.append(sp.Abs(sp.simplify(rate)))
    cost_integral = None
    if flow is not None:
        along = g.xreplace(dict(zip(states, flow)))
        cost_integral = _polynomial_integral(along)
    accel = _body_accel(model, rhs) if model.body is not None else None
    return ModeSolution(mode, rhs, flow, tuple(margins), tuple(rates), accel, g, cost_integral)


def _body_speed(model, rhs):
    """Give |p'| + |theta'| R: no point of the body moves faster (m/s)."""
    index = {s.name: i for i, s in enumerate(model.states)}
    px, py, th = (index[n] for n in model.body.pose)
    planar = sp.trigsimp(sp.expand(rhs[px] ** 2 + rhs[py] ** 2))
    radius = sp.sqrt(max(cx ** 2 + cy ** 2 for cx, cy in model.body.exact_corners))
    return sp.sqrt(planar) + sp.Abs(rhs[th]) * radius


def _body_accel(model, rhs):
    """Give |p''| + |theta'|² R + |theta''| R: no body point accelerates faster (m/s²)."""
    index = {s.name: i for i, s in enumerate(model.states)}
    states = model.state_symbols
    px, py, th = (index[n] for n in model.body.pose)

    def along(f):
        return sum(sp.diff(f, s) * r for s, r in zip(states, rhs))

    planar = sp.trigsimp(sp.expand(along(rhs[px]) ** 2 + along(rhs[py]) ** 2))
    radius = sp.sqrt(max(cx ** 2 + cy ** 2 for cx, cy in model.body.exact_corners))
    return sp.sqrt(planar) + radius * (rhs[th] ** 2 + sp.Abs(along(rhs[th])))


def _cascade(rhs, states):
    """Give the closed-form flow of ``x' = rhs`` from the initial state ``states``, or None."""
    solved = {}
    pending = list(range(len(states)))
    while pending:
        progressed = False
        for i in list(pending):
            x = states[i]
            deps = rhs[i].free_symbols & set(states)
            if not deps <= set(solved) | {x}:
                continue
            known = {d: solved[d].xreplace({TIME: _S}) for d in deps if d != x}
            f = rhs[i].xreplace(known)
            if x in deps:
                value = _self_linear(f, x)
            else:
                integral = integrate_from_zero(f, _S, TIME)
                value = None if integral is None else x + integral
            if value is None:
                return None
            solved[x] = value
            pending.remove(i)
            progressed = True
        if not progressed:
            return None
    return tuple(solved[x] for x in states)


def _self_linear(f, x):
    """Solve ``x' = a x + b(s)`` with a constant nonzero ``a`` by an integrating factor."""
    poly = sp.Poly(sp.expand(f), x) if f.is_polynomial(x) else None
    if poly is None or poly.degree() != 1:
        return None
    a, b = poly.all_coeffs()
    if not (a.is_number and a.is_nonzero):
        return None
    integral = integrate_from_zero(sp.exp(-a * _S) * b, _S, TIME)
    if integral is None:
        return None
    return sp.exp(a * TIME) * (x + integral)


def _polynomial_integral(f):
    f = sp.expand(f)
    if not f.is_polynomial(TIME):
        return None
    return sp.integrate(f, (TIME, 0, TIME))


def integrate_from_zero(f, s, t):
    """Give ``∫_0^t f(s) ds`` in closed form from hybridgen's table, or None.

    Handles sums of terms ``c * h(s)`` with ``h`` a polynomial, ``cos``/``sin`` of a polynomial
    phase of degree 1 or 2 (a leading coefficient of known sign for degree 2), or a polynomial times
    ``exp`` of a linear phase.
    """
    total = sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(f)):
        coeff, h = term.as_independent(s, as_Add=False)
        piece = _integrate_term(h, s, t)
        if piece is None:
            return None
        total += coeff * piece
    return total


def _phase(arg, s):
    """Give (a, b, c) with arg = a + b s + c s**2, or None."""
    arg = sp.expand(arg)
    if not arg.is_polynomial(s):
        return None
    poly = sp.Poly(arg, s)
    if poly.degree() > 2:
        return None
    coeffs = poly.all_coeffs()[::-1] + [sp.Integer(0)] * 3
    return coeffs[0], coeffs[1], coeffs[2]


def _integrate_term(h, s, t):
    if h == 1:
        return t
    if h.is_polynomial(s):
        return sp.integrate(h, (s, 0, t))
    if isinstance(h, (sp.cos, sp.sin)):
        abc = _phase(h.args[0], s)
        if abc is None:
            return None
        a, b, c = abc
        if c == 0:
            # ∫_0^t cos(a + b s) ds = t cos(a + b t / 2) sinc(b t / 2), exact also for b = 0.
            half = b * t / 2
            return t * h.func(a + half) * sp.sinc(half)
        if c.is_positive or c.is_negative:  # a number, or of parameters with declared signs
            return _fresnel(h.func, a, b, c, t)
        return None
    if h.is_Mul or isinstance(h, sp.exp):
        factors = sp.Mul.make_args(h)
        exps = [e for e in factors if isinstance(e, sp.exp)]
        rest = sp.Mul(*[e for e in factors if not isinstance(e, sp.exp)])
        if len(exps) == 1 and rest.is_polynomial(s):
            abc = _phase(exps[0].args[0], s)
            if abc is not None and abc[2] == 0 and abc[1].is_number:
                return sp.integrate(h, (s, 0, t), risch=False, conds="none")
    return None


def _fresnel(func, a, b, c, t):
    """∫_0^t func(a + b s + c s²) ds for c of known sign (c ≠ 0), through Fresnel integrals.

    With k = sqrt(2|c|/π), w(s) = k (s + b/(2c)) and φ = a - b²/(4c), the phase is
    φ ± (π/2) w², so the integral is (1/k) [α ΔC(w) + β ΔS(w)] with ΔC, ΔS the changes of the
    Fresnel integrals between w(0) and w(t) and (α, β) from the angle-sum formula.
    """
    k = sp.sqrt(2 * sp.Abs(c) / sp.pi)
    shift = b / (2 * c)
    phi = a - b ** 2 / (4 * c)
    w1, w0 = k * (t + shift), k * shift
    dC = sp.fresnelc(w1) - sp.fresnelc(w0)
    dS = sp.fresnels(w1) - sp.fresnels(w0)
    sign = 1 if c.is_positive else -1
    if func is sp.cos:
        return (sp.cos(phi) * dC - sign * sp.sin(phi) * dS) / k
    return (sp.sin(phi) * dC + sign * sp.cos(phi) * dS) / k

