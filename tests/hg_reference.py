"""Independent references for the kernel tests: the plant integrated by SciPy, the body by Shapely.

Nothing here calls hybridgen's solver, emitter or C code. The right-hand side is rebuilt from
``model.plant`` (the model file's equations) with the mode's inputs substituted; the body is a
Shapely polygon built from the model's body dimensions.
"""

import csv

import numpy as np
import shapely
import sympy as sp
from scipy.integrate import solve_ivp

RTOL = 1e-11
ATOL = 1e-12


def mode_rhs_exprs(model, mode):
    """f(x, cf(x)) of ``mode`` as SymPy expressions, straight from the model file's plant."""
    inputs = {sym: sp.sympify(mode.inputs[sym.name]) for sym in model.inputs}
    return [sp.sympify(f).xreplace(inputs) for f in model.plant]


def mode_rhs(model, mode, params=None):
    """A NumPy function ``f(t, y)`` of ``mode``'s plant; y may be (n,) or (n, k)."""
    args = list(model.state_symbols) + list(model.parameter_symbols)
    funcs = [sp.lambdify(args, e, modules="numpy") for e in mode_rhs_exprs(model, mode)]
    p = model.parameter_values(params)

    def f(t, y):
        vals = [fn(*y, *p) for fn in funcs]
        return np.array([np.broadcast_to(np.asarray(v, dtype=float), np.shape(y[0])) for v in vals])

    return f


def reference_solution(model, mode, x0, t_end, params=None, events=None):
    """solve_ivp (DOP853, rtol 1e-11, atol 1e-12) of ``mode`` from ``x0`` over [0, t_end], dense."""
    f = mode_rhs(model, mode, params)
    return solve_ivp(f, (0.0, float(t_end)), np.asarray(x0, dtype=float), method="DOP853",
                     rtol=RTOL, atol=ATOL, dense_output=True, events=events)


def body_polygons(body, poses):
    """Shapely polygons of the body rectangle at an (N, 3) array of (x, y, theta) poses."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    back, front = -body.rear_offset, body.length - body.rear_offset
    half = body.width / 2.0
    local = np.array([(back, -half), (front, -half), (front, half), (back, half)])
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    wx = poses[:, 0:1] + c * local[:, 0] - s * local[:, 1]
    wy = poses[:, 1:2] + s * local[:, 0] + c * local[:, 1]
    return shapely.polygons(np.stack([wx, wy], axis=-1))


def wall_geometry(walls):
    """A Shapely (Multi)LineString of an (n, 4) array of walls x1, y1, x2, y2."""
    walls = np.atleast_2d(np.asarray(walls, dtype=float))
    lines = [shapely.LineString([(w[0], w[1]), (w[2], w[3])]) for w in walls]
    return lines[0] if len(lines) == 1 else shapely.MultiLineString(lines)


def column(model, name):
    """trajectory.csv's header of state or input ``name``, as the README states it: ``name [unit]``
    with the model file's unit, or the name alone where the model gives none."""
    units = {s.name: s.unit for s in model.states}
    unit = units[name] if name in units else model.input_units[name]
    return f"{name} [{unit}]" if unit else name


def trajectory_clearance(model, walls, trajectory):
    """The smallest Shapely distance (m) from the body at every row of ``trajectory`` (a
    trajectory.csv path, or its rows as dicts) to ``walls`` (n x 4); 0 where any pose touches one."""
    if not isinstance(trajectory, list):
        with open(trajectory, newline="") as fh:
            trajectory = list(csv.DictReader(fh))
    poses = np.array([[float(r[column(model, n)]) for n in model.body.pose] for r in trajectory])
    lines = shapely.linestrings(np.asarray(walls, dtype=float).reshape(-1, 2, 2))
    _, distance = shapely.STRtree(lines).query_nearest(body_polygons(model.body, poses), return_distance=True)
    return float(distance.min())


def pose_columns(model):
    """Indices of the body pose states (x, y, theta) in the state vector."""
    index = {s.name: i for i, s in enumerate(model.states)}
    return [index[n] for n in model.body.pose]


WORST = {}


def record_worst(key, value):
    """Keep the largest ``value`` seen under ``key`` (listed at the end of the test run)."""
    value = float(value)
    if key not in WORST or value > WORST[key]:
        WORST[key] = value
