"""The lower bound of the cost still to come (hybridgen/solve/bound.py): recognised exactly where
the running cost is a weighted squared distance of the pose point plus nonnegative terms, refused
elsewhere, and below the true cost along sampled traces (SciPy's quad of g along the flows)."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from hybridgen.model.system import load_model
from hybridgen.solve.bound import cost_bound

from conftest import ROOT

MODELS = ROOT / "examples" / "models"


def _bound(path):
    m = load_model(path)
    return m, cost_bound(m, [m.rhs(q) for q in m.modes])


@pytest.mark.parametrize("name", ["tracked_car", "wheeled_car"])
def test_the_paper_cost_has_the_goal_distance_bound(name):
    m, b = _bound(MODELS / f"{name}.yaml")
    p = {s.name: s for s in m.parameter_symbols}
    assert (b.c, b.a, b.b) == (p["w_goal"], p["goal_x"], p["goal_y"])
    assert b.weights == (p["w_path"],)
    assert sp.Max(*b.speeds) == 1  # |(x', y')| = v = 1 m/s in every moving mode, 0 stopped


@pytest.mark.parametrize("name", ["two_tanks", "steering_wheel"])
def test_models_without_a_body_get_no_bound(name):
    assert _bound(MODELS / f"{name}.yaml")[1] is None


@pytest.mark.parametrize("cost, reason", [
    ("w_goal*((x - goal_x)**2 + (y - goal_y)**2) - theta", "a term that can be negative"),
    ("w_goal*((x - goal_x)**2 + (y - goal_y)**2) + sin(theta)", "a term that can be negative"),
    ("w_goal*((x - goal_x)**2 + 2*(y - goal_y)**2)", "not a distance (other weight on y)"),
    ("w_goal*x*y + (x - goal_x)**2 + (y - goal_y)**2", "a cross term"),
    ("theta**2", "no distance term at all"),
])
def test_other_costs_get_no_bound(tmp_path, cost, reason):
    text = (MODELS / "tracked_car.yaml").read_text()
    start = text.index("\ncost:")
    end = text.index("\n", start + 1)
    (tmp_path / "m.yaml").write_text(text[:start] + f"\ncost: {cost}" + text[end:])
    assert _bound(tmp_path / "m.yaml")[1] is None, reason


def _cost_along(s, k, mode, x, env, goal):
    return float(np.sum((k.flow(mode, x, s, env)[:2] - goal) ** 2))


def _distance_bound(s, d0):
    return max(0.0, d0 - s) ** 2  # c = 1, v = 1 m/s


def test_the_bound_is_below_the_cost_along_random_traces(kernels):
    """∫ c max(0, d - v s)² ds <= ∫ g ds over a random sequence of dwells of the tracked car."""
    k = kernels("tracked_car")
    m, b = _bound(MODELS / "tracked_car.yaml")
    env = k.environment(None, {"w_goal": 1.0, "w_path": 0.0})
    rng = np.random.default_rng(2)
    modes = [q.name for q in m.modes]
    for _ in range(40):
        x = np.array([rng.uniform(0, 8), rng.uniform(0, 4), rng.uniform(-np.pi, np.pi)])
        gx, gy = (next(p.default for p in m.parameters if p.name == n) for n in ("goal_x", "goal_y"))
        d0 = np.hypot(x[0] - gx, x[1] - gy)
        total, horizon = 0.0, rng.uniform(0.5, 2.0)
        left = horizon
        goal = np.array([gx, gy])
        while left > 1e-12:
            q, dwell = modes[rng.integers(len(modes))], min(left, rng.uniform(0.1, 0.5))
            total += quad(_cost_along, 0, dwell, args=(k, q, x, env, goal), epsabs=1e-12)[0]
            x, left = k.flow(q, x, dwell, env), left - dwell
        bound = quad(_distance_bound, 0, horizon, args=(d0,))[0]
        assert bound <= total + 1e-9


def test_a_shifted_square_keeps_a_bound_whose_constant_is_checked_when_run(tmp_path):
    """w ((x - gx)² + (y - gy)²) - x is w |p - (gx + 1/(2w), gy)|² plus a constant: the bound keeps
    that constant among the weights checked >= 0 at run time."""
    text = (MODELS / "tracked_car.yaml").read_text()
    start = text.index("\ncost:")
    end = text.index("\n", start + 1)
    (tmp_path / "m.yaml").write_text(text[:start] + "\ncost: w_goal*((x - goal_x)**2 + (y - goal_y)**2) - x"
                                     + text[end:])
    m, b = _bound(tmp_path / "m.yaml")
    p = {s.name: s for s in m.parameter_symbols}
    assert sp.simplify(b.a - (p["goal_x"] + 1 / (2 * p["w_goal"]))) == 0
    assert sp.simplify(b.weights[0] - (-p["goal_x"] - 1 / (4 * p["w_goal"]))) == 0


def test_the_cost_to_go_read_at_the_pose_point_is_a_nonnegative_term(tmp_path):
    """w_path cost_to_go(x, y)² is a function of the pose point but no polynomial in it: one of the
    nonnegative terms, as when it is read ahead of the pose (it raised SymPy's PolynomialError)."""
    text = (MODELS / "tracked_car.yaml").read_text()
    start = text.index("\ncost:")
    end = text.index("\n", start + 1)
    (tmp_path / "m.yaml").write_text(text[:start] + "\ncost: w_goal*((x - goal_x)**2 + (y - goal_y)**2)"
                                     " + w_path*cost_to_go(x, y)**2" + text[end:])
    m, b = _bound(tmp_path / "m.yaml")
    p = {s.name: s for s in m.parameter_symbols}
    assert (b.c, b.a, b.b) == (p["w_goal"], p["goal_x"], p["goal_y"])
    assert b.weights == (p["w_path"],)
