"""Closed-form and numeric flows, and segment costs, against independent references.

* Kernel flows vs SciPy's DOP853 (rtol 1e-11, atol 1e-12) on the plant rebuilt from the model
  file with the mode's inputs substituted (never hybridgen's own ``rhs``).
* The tracked car's symbolic flow vs the paper's formula, proven exactly by SymPy.
* The wheeled car's Fresnel flows satisfy x' = f(x) to 30 digits (mpmath through evalf).
* Segment costs vs ``scipy.integrate.quad`` of g along the solve_ivp dense output.
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad, solve_ivp

from conftest import MODEL_NAMES
from hg_reference import ATOL, RTOL, mode_rhs, mode_rhs_exprs, record_worst, reference_solution

N_STATES_PER_MODE = 20
T_MAX = {"two_tanks": 4.0}  # longest dwell tested (s); 1.5 s otherwise
FLOW_TOL = 1e-8
# two_tanks has no closed form: its kernels integrate with fixed-step RK4 (h = max_step = 5 ms),
# whose global error (~h^4) is well above the closed forms' round-off, so it gets 1e-7.
FLOW_TOL_RK4 = 1e-7
LOW_LEVEL = 0.02  # two_tanks dwells are cut before a tank falls below this level (m)


def random_states(name, rng, n):
    """n initial states of model ``name`` spread over its interesting range."""
    if name == "tracked_car":
        return np.c_[rng.uniform(-5, 5, (n, 2)), rng.uniform(-2 * np.pi, 2 * np.pi, n)]
    if name == "wheeled_car":
        x = np.c_[rng.uniform(-5, 5, (n, 2)), rng.uniform(-2 * np.pi, 2 * np.pi, n),
                  rng.uniform(-3, 3, n)]
        # curvatures within 1e-8 of 0, where sinc / Fresnel forms could lose accuracy
        near_zero = [3e-9, -7e-10, 0.0]
        x[:min(3, n), 3] = near_zero[:min(3, n)]
        return x
    if name == "steering_wheel":
        return rng.uniform(-np.pi / 4, np.pi / 4, (n, 1))
    if name == "two_tanks":
        return rng.uniform(0.05, 1.5, (n, 2))
    raise AssertionError(name)


def random_dwells(name, rng, n):
    """n dwell times in (0, T_MAX], including the end points' neighbourhoods."""
    t_max = T_MAX.get(name, 1.5)
    t = t_max * (1.0 - rng.uniform(0.0, 1.0, n))  # in (0, t_max]
    t[-2:] = [t_max, 1e-6]
    return t


def _low_level_event(model):
    """A terminal solve_ivp event: the lowest tank level falls to LOW_LEVEL."""
    def event(t, y):
        return min(y) - LOW_LEVEL
    event.terminal = True
    event.direction = -1
    return event


def mode_cases(name):
    from hybridgen.model.system import load_model

    from conftest import model_path

    model = load_model(model_path(name))
    return [(name, m.name) for m in model.modes]


ALL_MODES = [case for name in MODEL_NAMES for case in mode_cases(name)]


def _reference_states(model, mode, x0s, ts):
    """Reference states after ts[i] from x0s[i], and the dwells actually used.

    The closed-form models are integrated all at once (one vectorised system, dense output);
    two_tanks is integrated state by state and its dwells are shortened where a level would fall
    below LOW_LEVEL (sqrt(h) is not Lipschitz at 0 and the tank would empty).
    """
    if model.name == "two_tanks":
        refs, used = [], []
        for x0, t in zip(x0s, ts):
            sol = reference_solution(model, mode, x0, t, events=_low_level_event(model))
            t_end = t if sol.status == 0 else 0.9 * sol.t[-1]
            used.append(t_end)
            refs.append(sol.sol(t_end))
        return np.array(refs), np.array(used)
    n, k = x0s.shape[1], len(x0s)
    f = mode_rhs(model, mode)

    def big(t, y):
        return f(t, y.reshape(n, k)).reshape(-1)

    sol = solve_ivp(big, (0.0, float(ts.max())), x0s.T.reshape(-1), method="DOP853", rtol=RTOL,
                    atol=ATOL, dense_output=True)
    assert sol.success, sol.message
    refs = np.array([sol.sol(t).reshape(n, k)[:, i] for i, t in enumerate(ts)])
    return refs, ts


@pytest.mark.parametrize("name,mode_name", ALL_MODES)
def test_flow_matches_solve_ivp(kernels, name, mode_name):
    k = kernels(name)
    model = k.model
    mode = model.mode(mode_name)
    rng = np.random.default_rng(sum(map(ord, name + mode_name)))  # deterministic per mode
    x0s = random_states(name, rng, N_STATES_PER_MODE)
    ts = random_dwells(name, rng, N_STATES_PER_MODE)
    refs, ts = _reference_states(model, mode, x0s, ts)
    got = k.flow(mode_name, x0s, ts)
    err = np.abs(got - refs)
    tol = FLOW_TOL_RK4 if name == "two_tanks" else FLOW_TOL
    record_worst(f"flow |kernel - solve_ivp| {name}", err.max())
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= tol, (
        f"{name}/{mode_name}: worst flow error {err.max():.3e} at x0={x0s[worst[0]].tolist()} "
        f"t={ts[worst[0]]!r} state {model.states[worst[1]].name}: kernel {got[worst]!r}, "
        f"reference {refs[worst]!r}")


@pytest.mark.parametrize("u0", [3e-9, -7e-10, 0.0, 1e-300, -1e-8])
def test_wheeled_flow_near_zero_curvature(kernels, u0):
    """Every wheeled-car mode from a curvature within 1e-8 of 0 vs solve_ivp, several dwells."""
    k = kernels("wheeled_car")
    model = k.model
    rng = np.random.default_rng(7)
    for mode in model.modes:
        x0s = np.c_[rng.uniform(-3, 3, (6, 2)), rng.uniform(-4, 4, 6), np.full(6, u0)]
        ts = np.array([1.5, 1.0, 0.3, 1e-3, 1e-7, 0.77])
        refs, _ = _reference_states(model, mode, x0s, ts)
        got = k.flow(mode.name, x0s, ts)
        err = np.abs(got - refs).max()
        record_worst("flow |kernel - solve_ivp| wheeled_car, u0 ~ 0", err)
        assert err <= FLOW_TOL, f"{mode.name} u0={u0!r}: flow error {err:.3e}"


def test_flow_at_zero_dwell_is_identity(kernels):
    rng = np.random.default_rng(3)
    for name in MODEL_NAMES:
        k = kernels(name)
        x0s = random_states(name, rng, 10)
        for mode in k.model.modes:
            got = k.flow(mode.name, x0s, 0.0)
            np.testing.assert_allclose(got, x0s, rtol=0, atol=1e-15, err_msg=f"{name}/{mode.name}")


# ---------------------------------------------------------------------------------------------
# exact symbolic checks

def _replace_sinc(expr):
    return expr.replace(sp.sinc, lambda z: sp.sin(z) / z)


def _is_zero(expr):
    expr = sp.expand_trig(sp.expand(expr))
    return sp.simplify(expr) == 0 or sp.trigsimp(expr) == 0


def test_tracked_forward_left_is_papers_formula(solutions):
    sol = solutions("tracked_car")
    model = sol.model
    x, y, theta = model.state_symbols
    t = sp.Symbol("t", real=True)
    ms = next(m for m in sol.modes if m.mode.name == "forward_left")
    v, u = 1, 2
    assert {k: sp.sympify(vv) for k, vv in ms.mode.inputs.items()} == {"v": v, "u": u}
    fx, fy, fth = ms.flow
    assert t in fx.free_symbols and {s.name for s in fx.free_symbols} == {"t", "x", "theta"}
    paper_x = x + (sp.sin(theta + v * u * t) - sp.sin(theta)) / u
    paper_y = y - (sp.cos(theta + v * u * t) - sp.cos(theta)) / u
    paper_th = theta + v * u * t
    # the flow is written with sinc; away from t = 0 sinc(z) = sin(z)/z, and at t = 0 both are x0
    assert _is_zero(_replace_sinc(fx) - paper_x)
    assert _is_zero(_replace_sinc(fy) - paper_y)
    assert sp.expand(fth - paper_th) == 0
    assert not _is_zero(_replace_sinc(fx) - paper_x.subs(theta, theta + sp.Rational(1, 10)))  # control
    assert sp.simplify(fx.subs(t, 0) - x) == 0 and sp.simplify(fy.subs(t, 0) - y) == 0
    # and through SymPy's own rewrite of sinc (a Piecewise whose t != 0 branch is sin(t)/t)
    rewritten = sp.piecewise_fold(fx.rewrite(sp.sin))
    branches = rewritten.args if isinstance(rewritten, sp.Piecewise) else [(rewritten, True)]
    assert _is_zero(branches[0][0] - paper_x)


def test_tracked_forward_straight_is_papers_formula(solutions):
    sol = solutions("tracked_car")
    x, y, theta = sol.model.state_symbols
    t = sp.Symbol("t", real=True)
    ms = next(m for m in sol.modes if m.mode.name == "forward_straight")
    assert sp.simplify(ms.flow[0] - (x + t * sp.cos(theta))) == 0
    assert sp.simplify(ms.flow[1] - (y + t * sp.sin(theta))) == 0
    assert sp.simplify(ms.flow[2] - theta) == 0


@pytest.mark.parametrize("mode_name", ["forward_left", "forward_right", "reverse_left", "reverse_right",
                                       "reverse_straight", "stop"])
def test_tracked_flows_solve_plant_exactly(solutions, mode_name):
    """d/dt flow - f(flow) == 0 exactly and flow(0) == x0 for the other tracked-car modes."""
    sol = solutions("tracked_car")
    model = sol.model
    states = model.state_symbols
    t = sp.Symbol("t", real=True)
    mode = model.mode(mode_name)
    ms = next(m for m in sol.modes if m.mode.name == mode_name)
    flow = [_replace_sinc(f) for f in ms.flow]
    rhs = mode_rhs_exprs(model, mode)
    at_flow = dict(zip(states, flow))
    for f, g in zip(flow, rhs):
        assert _is_zero(sp.diff(f, t) - g.xreplace(at_flow)), mode_name
    for f, s in zip(ms.flow, states):
        assert sp.simplify(f.subs(t, 0) - s) == 0


WHEELED_CLOSED_MODES = ["steer_left_fwd", "steer_left_rev", "steer_right_fwd", "steer_right_rev",
                        "hold_fwd", "hold_rev"]


@pytest.mark.parametrize("mode_name", WHEELED_CLOSED_MODES)
def test_wheeled_flow_satisfies_plant_to_30_digits(solutions, mode_name):
    """x'(t) - f(x(t)) of the closed form (Fresnel / sinc) vanishes to 30 digits."""
    sol = solutions("wheeled_car")
    model = sol.model
    states = model.state_symbols
    t = sp.Symbol("t", real=True)
    mode = model.mode(mode_name)
    ms = next(m for m in sol.modes if m.mode.name == mode_name)
    flow = [_replace_sinc(f) for f in ms.flow]
    rhs = mode_rhs_exprs(model, mode)
    at_flow = dict(zip(states, flow))
    residuals = [sp.diff(f, t) - g.xreplace(at_flow) for f, g in zip(flow, rhs)]
    rng = np.random.default_rng(11)
    worst = 0.0
    for i in range(6):
        point = {states[0]: sp.Rational(int(rng.integers(-3000, 3000)), 1000),
                 states[1]: sp.Rational(int(rng.integers(-3000, 3000)), 1000),
                 states[2]: sp.Rational(int(rng.integers(-3142, 3142)), 1000),
                 states[3]: sp.Rational(int(rng.integers(-3000, 3000)), 1000),
                 t: sp.Rational(int(rng.integers(1, 1500)), 1000)}
        if i == 0:
            point[states[3]] = sp.Integer(0)
        for r in residuals:
            value = abs(sp.N(r.xreplace(point), 30))
            worst = max(worst, float(value))
            assert value < 1e-20, (mode_name, point, value)
    # the initial condition: flow(0) == x0
    point = dict(zip(states, [sp.Rational(1, 3), sp.Rational(-2, 7), sp.Rational(5, 4), sp.Rational(7, 10)]))
    for f, s in zip(ms.flow, states):
        assert abs(sp.N((f.subs(t, 0) - s).xreplace(point), 30)) < 1e-25
    record_worst("wheeled closed-form ODE residual (30 digits)", worst)
    # negative control: the same check against the plant with the speed reversed must fail
    other = mode_rhs_exprs(model, model.mode(mode_name.replace("fwd", "tmp").replace("rev", "fwd")
                                             .replace("tmp", "rev")))
    wrong = sp.diff(flow[0], t) - other[0].xreplace(at_flow)
    assert abs(sp.N(wrong.xreplace(point | {t: sp.Rational(1, 2)}), 30)) > 1e-3


@pytest.mark.parametrize("speed", [0.655, 0.3])
def test_racecar_flows_with_a_signed_speed_parameter(speed):
    """The racecar's speed is a parameter declared positive: every mode keeps a closed form
    (Fresnel integrals need the sign of the phase rate speed * du / 2), and its kernel flows at
    the default and at a slower speed match DOP853 on the model file's plant at that speed."""
    from hybridgen.kernels.compiled import KernelError, compile_model
    from hybridgen.solve.cascade import solve_model

    from conftest import model_path

    k = compile_model(model_path("racecar"))
    model = k.model
    assert {ms.method for ms in solve_model(model).modes} == {"closed form"}
    env = k.environment(params={"speed": speed})
    rng = np.random.default_rng(int(speed * 1000))
    for mode in model.modes:
        x0s = np.c_[rng.uniform(-3, 3, (8, 2)), rng.uniform(-4, 4, 8), rng.uniform(-2.5, 2.5, 8)]
        ts = np.array([0.4, 1.5, 0.1, 1e-6, 0.77, 1.0, 0.25, 1.2])
        got = k.flow(mode.name, x0s, ts, env)
        for x0, t, g in zip(x0s, ts, got):
            ref = reference_solution(model, mode, x0, t, params={"speed": speed}).sol(t)
            err = np.abs(g - ref).max()
            record_worst("flow |kernel - solve_ivp| racecar, speed a parameter", err)
            assert err <= FLOW_TOL, f"{mode.name} speed {speed}: flow error {err:.3e} from {x0.tolist()}, t {t}"
    for wrong in ({"speed": -speed}, [-speed if p.name == "speed" else p.default for p in model.parameters]):
        with pytest.raises(KernelError, match="declared positive"):
            k.environment(params=wrong)  # as a dict or as the vector itself


# ---------------------------------------------------------------------------------------------
# segment costs

COST_RTOL = 1e-8


@pytest.mark.parametrize("name,mode_name", ALL_MODES)
def test_segment_cost_matches_quad(kernels, name, mode_name):
    k = kernels(name)
    model = k.model
    mode = model.mode(mode_name)
    states = model.state_symbols
    params = model.parameter_symbols
    inputs = {sym: sp.sympify(mode.inputs[sym.name]) for sym in model.inputs}
    no_field = {"cost_to_go": lambda x, y: 0.0}  # no field given: 0
    g = sp.lambdify(states + params, sp.sympify(model.cost).xreplace(inputs), modules=[no_field, "math"])
    pvals = model.parameter_values()
    rng = np.random.default_rng(sum(map(ord, mode_name)) + 99)
    x0s = random_states(name, rng, 6)
    ts = random_dwells(name, rng, 6)
    worst = 0.0
    for x0, t in zip(x0s, ts):
        events = _low_level_event(model) if name == "two_tanks" else None
        sol = reference_solution(model, mode, x0, t, events=events)
        if name == "two_tanks" and sol.status == 1:
            t = 0.9 * sol.t[-1]
        breaks = [b for b in sol.t[1:-1] if b < t][:400]
        ref, abserr = quad(lambda s, sol=sol: g(*sol.sol(s), *pvals), 0.0, t, points=breaks or None,
                           epsabs=0.0, epsrel=1e-13, limit=1000)
        got = k.segment_cost(mode_name, x0, t)
        rel = abs(got - ref) / max(abs(ref), 1e-300)
        worst = max(worst, rel)
        assert rel <= COST_RTOL, (f"{name}/{mode_name} x0={x0.tolist()} t={t!r}: kernel {got!r}, "
                                  f"quad {ref!r} (relative error {rel:.3e})")
    record_worst(f"segment_cost relative error {name}", worst)


def test_segment_cost_zero_dwell(kernels):
    for name in MODEL_NAMES:
        k = kernels(name)
        x0 = random_states(name, np.random.default_rng(5), 1)[0]
        for mode in k.model.modes:
            assert k.segment_cost(mode.name, x0, 0.0) == 0.0
