"""time_to_violation against an independent dense scan.

For each case the invariants are re-checked by hand-written predicates: the body vs the walls with
Shapely (body polygon intersects a wall -> violated; with a safety margin: distance < safety) and
the scalar limits (u <= 3, |phi| <= pi/4, h1 >= 0.01) written out here, never through the
kernels' margin code. The states come from ``kernels.flow`` (verified separately against SciPy in
test_solve.py). The predicate is evaluated on 20001 times over [0, t_cap]; the first violating
sample is bracketed by bisection to 1e-12 s, then

* ``|t_hit - t_ref| <= 1e-9`` and the violated invariant is the one found by the scan,
* no scan sample before t_hit is violated and the state at t_hit is not (it is "provably safe"),
* when the scan finds nothing: ``which == -1`` and ``t_hit == t_cap``.
"""

import math

import numpy as np
import pytest
import shapely

from hg_reference import body_polygons, pose_columns, record_worst, wall_geometry

N_SCAN = 20001
BISECT_TOL = 1e-12
T_TOL = 1e-9


# ---------------------------------------------------------------------------------------------
# the independent predicates

# violated(X) for each scalar invariant, by its text in the model file: the opposite inequality.
SCALAR_VIOLATED = {
    "u <= 3": lambda X: X[:, 3] > 3.0,
    "u >= -3": lambda X: X[:, 3] < -3.0,
    "phi >= -pi/4": lambda X: X[:, 0] < -math.pi / 4,
    "phi <= pi/4": lambda X: X[:, 0] > math.pi / 4,
    "h1 >= 0.01": lambda X: X[:, 0] < 0.01,
    "h2 >= 0.01": lambda X: X[:, 1] < 0.01,
    "h1 <= 2": lambda X: X[:, 0] > 2.0,
}


class Scan:
    """The invariants of one mode along one dwell, checked independently of the kernels' margins."""

    def __init__(self, k, mode, x0, walls=None, safety=0.0):
        self.k, self.mode, self.x0 = k, mode, np.asarray(x0, dtype=float)
        self.model = k.model
        self.walls = None if walls is None else np.atleast_2d(np.asarray(walls, dtype=float))
        self.safety = safety
        self.geom = None
        if self.walls is not None and len(self.walls):
            self.geom = wall_geometry(self.walls)
            shapely.prepare(self.geom)
        self.invariants = self.model.mode(mode).invariants

    def states(self, ts):
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        return self.k.flow(self.mode, np.broadcast_to(self.x0, (len(ts), len(self.x0))), ts)

    def violated(self, ts):
        """Boolean (n_times, n_invariants): which invariants fail at each time."""
        X = self.states(ts)
        out = np.zeros((len(X), len(self.invariants)), dtype=bool)
        for j, inv in enumerate(self.invariants):
            if inv.is_collision:
                if self.geom is None:
                    continue
                polys = body_polygons(self.model.body, X[:, pose_columns(self.model)])
                if self.safety > 0:
                    out[:, j] = shapely.distance(polys, self.geom) < self.safety
                else:
                    out[:, j] = shapely.intersects(polys, self.geom)
            else:
                out[:, j] = SCALAR_VIOLATED[inv.name](X)
        return out

    def reference(self, t_cap):
        """(times, any-violated per time, t_ref or None, which_ref) of the dense scan + bisection."""
        ts = np.linspace(0.0, t_cap, N_SCAN)
        viol = self.violated(ts)
        anyv = viol.any(axis=1)
        if not anyv.any():
            return ts, anyv, None, -1
        i = int(np.argmax(anyv))
        if i == 0:
            return ts, anyv, 0.0, int(np.argmax(viol[0]))
        lo, hi = ts[i - 1], ts[i]
        while hi - lo > BISECT_TOL:
            mid = 0.5 * (lo + hi)
            if self.violated(mid)[0].any():
                hi = mid
            else:
                lo = mid
        return ts, anyv, 0.5 * (lo + hi), int(np.argmax(self.violated(hi)[0]))


def check_case(k, mode, x0, t_cap, walls=None, safety=0.0, label=""):
    """Run time_to_violation and compare it with the scan; gives (t_hit, which, t_ref)."""
    env = k.environment(walls, safety=safety) if (walls is not None or safety) else None
    t_hit, which = k.time_to_violation(mode, x0, t_cap, env)
    scan = Scan(k, mode, x0, walls, safety)
    ts, anyv, t_ref, which_ref = scan.reference(t_cap)
    where = (f"{label} mode={mode} x0={np.asarray(x0).tolist()} t_cap={t_cap} safety={safety} "
             f"walls={None if walls is None else np.asarray(walls).tolist()}")
    if t_ref is None:
        assert which == -1 and t_hit == t_cap, (
            f"{where}: the scan finds no violation but time_to_violation gives ({t_hit!r}, {which})")
        return t_hit, which, None
    assert which == which_ref, (f"{where}: violated invariant {which}, scan says {which_ref} "
                                f"(t_hit={t_hit!r}, t_ref={t_ref!r})")
    err = abs(t_hit - t_ref)
    record_worst(f"time_to_violation |t_hit - t_ref| {k.model.name}", err)
    assert err <= T_TOL, f"{where}: t_hit={t_hit!r} but the scan's first crossing is {t_ref!r} ({err:.3e})"
    assert t_hit <= t_ref + 2 * BISECT_TOL, f"{where}: t_hit={t_hit!r} is after the crossing {t_ref!r}"
    assert not anyv[ts < t_hit].any(), f"{where}: a scan sample before t_hit={t_hit!r} is violated"
    if t_hit > 0:
        assert not scan.violated(t_hit)[0].any(), f"{where}: the state at t_hit={t_hit!r} is violated"
    return t_hit, which, t_ref


# ---------------------------------------------------------------------------------------------
# random cases for the cars

def _body_point(model, pose, rng):
    """A random point of the body rectangle at ``pose`` (world frame)."""
    b = model.body
    bx = rng.uniform(-b.rear_offset, b.length - b.rear_offset)
    by = rng.uniform(-b.width / 2, b.width / 2)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.array([pose[0] + c * bx - s * by, pose[1] + s * bx + c * by])


def _wall_through(point, rng, length=None):
    ang = rng.uniform(0, math.pi)
    length = rng.uniform(0.1, 1.5) if length is None else length
    d = np.array([math.cos(ang), math.sin(ang)])
    f = rng.uniform(0, 1)
    return np.r_[point - f * length * d, point + (1 - f) * length * d]


def _car_state(name, rng):
    x0 = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)]
    if name == "wheeled_car":
        x0.append(rng.uniform(-3, 3))
    return np.array(x0)


def _car_walls(k, mode, x0, t_cap, rng, kind):
    """Walls for one case: crossing the body at a random time, nearby, or a small random set."""
    model = k.model
    cols = pose_columns(model)
    for _ in range(20):
        t_c = rng.uniform(0.05, t_cap)
        pose = k.flow(mode, x0, t_c)[cols]
        if kind == "crossing":
            walls = _wall_through(_body_point(model, pose, rng), rng)[None, :]
        elif kind == "near":
            offset = rng.uniform(0.25, 0.8) * np.array([math.cos(a := rng.uniform(0, 2 * math.pi)),
                                                        math.sin(a)])
            walls = _wall_through(pose[:2] + offset, rng)[None, :]
        else:  # a small random set: one crossing wall, the others nearby or random
            n = int(rng.integers(2, 6))
            walls = [_wall_through(_body_point(model, pose, rng), rng)]
            for _ in range(n - 1):
                centre = pose[:2] + rng.uniform(-1.2, 1.2, 2)
                walls.append(_wall_through(centre, rng))
            walls = np.array(walls)
        polys = body_polygons(model.body, x0[cols][None, :])
        if not shapely.intersects(polys[0], wall_geometry(walls)) or rng.uniform() < 0.05:
            return walls  # mostly a free start; now and then one that collides at t = 0
    return walls


TRACKED_MODES = ["forward_left", "forward_straight", "forward_right", "reverse_left",
                 "reverse_straight", "reverse_right", "stop"]
WHEELED_MODES = ["steer_left_fwd", "hold_fwd", "steer_right_fwd", "steer_left_rev", "hold_rev",
                 "steer_right_rev", "hold_stop"]


@pytest.mark.parametrize("name,modes", [("tracked_car", TRACKED_MODES), ("wheeled_car", WHEELED_MODES)])
@pytest.mark.parametrize("kind", ["crossing", "near", "set"])
def test_cars_near_walls(kernels, name, modes, kind):
    k = kernels(name)
    rng = np.random.default_rng(sum(map(ord, name + kind)))
    outcomes = {"hit": 0, "free": 0, "at start": 0}
    for i in range(14):
        mode = modes[i % len(modes)]
        x0 = _car_state(name, rng)
        t_cap = 1.5 if i % 3 else 0.4
        walls = _car_walls(k, mode, x0, t_cap, rng, kind)
        t_hit, which, t_ref = check_case(k, mode, x0, t_cap, walls, label=f"{name}/{kind}#{i}")
        outcomes["free" if t_ref is None else "at start" if t_ref == 0 else "hit"] += 1
    if kind == "crossing":
        assert outcomes["hit"] >= 8, outcomes  # the generator does produce crossings


@pytest.mark.parametrize("name", ["tracked_car", "wheeled_car"])
def test_cars_with_safety_margin(kernels, name):
    """With safety s > 0 the invariant fails where the body comes closer than s to a wall."""
    k = kernels(name)
    rng = np.random.default_rng(2024 + len(name))
    modes = TRACKED_MODES if name == "tracked_car" else WHEELED_MODES
    for i in range(10):
        mode = modes[i % (len(modes) - 1)]  # moving modes
        x0 = _car_state(name, rng)
        walls = _car_walls(k, mode, x0, 1.5, rng, "near" if i % 2 else "crossing")
        check_case(k, mode, x0, 1.5, walls, safety=float(rng.choice([0.05, 0.2])),
                   label=f"{name}/safety#{i}")


def test_cars_many_walls_with_grid(kernels):
    """30 walls (the environment then uses its grid): same answers as the scan."""
    k = kernels("tracked_car")
    rng = np.random.default_rng(99)
    for i in range(5):
        mode = TRACKED_MODES[i]
        x0 = _car_state("tracked_car", rng)
        walls = _car_walls(k, mode, x0, 1.5, rng, "crossing")
        extra = np.array([_wall_through(x0[:2] + rng.uniform(-3, 3, 2), rng) for _ in range(29)])
        walls = np.vstack([walls, extra])
        check_case(k, mode, x0, 1.5, walls, label=f"grid#{i}")


def test_car_without_walls_never_violates(kernels):
    k = kernels("tracked_car")
    rng = np.random.default_rng(1)
    for mode in TRACKED_MODES:
        x0 = _car_state("tracked_car", rng)
        assert k.time_to_violation(mode, x0, 1.5) == (1.5, -1)


def test_car_head_on_wall_exact_time(kernels):
    """forward_straight towards a wall x = 1.5 from x = 0, heading 0: the front (0.5 m) hits at 1 s."""
    k = kernels("tracked_car")
    walls = np.array([[1.5, -1.0, 1.5, 1.0]])
    t_hit, which = k.time_to_violation("forward_straight", np.array([0.0, 0.0, 0.0]), 1.5, walls)
    assert which == 0
    assert 1.0 - 1e-9 <= t_hit <= 1.0
    check_case(k, "forward_straight", np.array([0.0, 0.0, 0.0]), 1.5, walls)


# ---------------------------------------------------------------------------------------------
# scalar limits: the steering wheel's +-pi/4 and the wheeled car's |u| <= 3

def test_steering_wheel_limits(kernels):
    k = kernels("steering_wheel")
    rng = np.random.default_rng(5)
    q = math.pi / 4
    cases = [("TWL", -q + d) for d in rng.uniform(0.0, 0.1, 12)]
    cases += [("TWR", q - d) for d in rng.uniform(0.0, 0.1, 12)]
    cases += [("TWL", -q), ("TWR", q), ("TWL", -q + 1e-13), ("TWR", q - 5e-12),
              ("TWL", math.nextafter(-q, -1.0)), ("TWR", math.nextafter(q, 1.0)),  # outside at t = 0
              ("TWL", q), ("TWR", -q), ("STOP", q), ("STOP", 2.0)]
    hits = 0
    for mode, phi0 in cases:
        t_cap = float(rng.choice([1.0, 8.0]))
        _, which, t_ref = check_case(k, mode, np.array([phi0]), t_cap, label="steering")
        hits += t_ref is not None
    assert hits >= 10


def test_steering_wheel_crossing_time_formula(kernels):
    """TWL from phi0 crosses -pi/4 at (phi0 + pi/4) / 0.01 s."""
    k = kernels("steering_wheel")
    for phi0 in (-0.75, -0.72, -0.78):
        t_star = (phi0 + math.pi / 4) / 0.01
        t_hit, which = k.time_to_violation("TWL", np.array([phi0]), 8.0)
        assert which == 0 and abs(t_hit - t_star) <= 1e-9, (phi0, t_hit, t_star)


@pytest.mark.parametrize("mode", ["steer_left_fwd", "steer_left_stop", "steer_left_rev",
                                  "steer_right_fwd", "steer_right_stop", "steer_right_rev"])
def test_wheeled_curvature_limit(kernels, mode):
    k = kernels("wheeled_car")
    rng = np.random.default_rng(sum(map(ord, mode)))
    sign = 1.0 if "left" in mode else -1.0
    for i in range(6):
        x0 = _car_state("wheeled_car", rng)
        x0[3] = sign * (3.0 - rng.uniform(0.0, 0.6))
        if i == 0:
            x0[3] = sign * 3.0  # on the limit: holds at 0, fails right after
        t_cap = 0.4 if i % 2 else 1.5
        t_hit, which, t_ref = check_case(k, mode, x0, t_cap, label="curvature")
        assert which == 1 and t_ref is not None  # [0] no_collision (no walls), [1] the limit
        assert abs(t_hit - (3.0 - sign * x0[3]) / 5.0) <= T_TOL


def test_wheeled_curvature_limit_vs_walls(kernels):
    """Walls and the u-limit compete: the scan decides which invariant fails first."""
    k = kernels("wheeled_car")
    rng = np.random.default_rng(77)
    seen = set()
    for i in range(12):
        mode = ["steer_left_fwd", "steer_right_rev", "steer_left_rev", "steer_right_fwd"][i % 4]
        x0 = _car_state("wheeled_car", rng)
        x0[3] = (1 if "left" in mode else -1) * rng.uniform(1.5, 3.0)
        walls = _car_walls(k, mode, x0, 1.0, rng, "crossing")
        _, which, _ = check_case(k, mode, x0, 1.0, walls, label="curvature+walls")
        seen.add(which)
    assert {0, 1} <= seen, seen


def test_two_tanks_low_level(kernels):
    """shut drains h1 to 0.01: scan on the RK4 flow (1e-9) and the exact Torricelli time.

    h1(t) = (sqrt(h1_0) - k1 t / 2)^2 exactly, so h1 = 0.01 at t* = 2 (sqrt(h1_0) - 0.1) / k1.
    The kernel flow is RK4 with 5 ms steps, so against t* the tolerance is 1e-7 s.
    """
    k = kernels("two_tanks")
    k1 = dict(zip([p.name for p in k.model.parameters], k.model.parameter_values()))["k1"]
    rng = np.random.default_rng(8)
    for h10 in [*rng.uniform(0.02, 0.15, 3), 0.3]:  # the last one does not reach 0.01 by t_cap
        x0 = np.array([h10, 1.0])
        t_hit, which, t_ref = check_case(k, "shut", x0, 2.0, label="two_tanks")
        t_star = 2 * (math.sqrt(h10) - 0.1) / k1
        if t_star <= 2.0:
            assert which == 0 and abs(t_hit - t_star) <= 1e-7, (h10, t_hit, t_star)
            record_worst("two_tanks |t_hit - exact Torricelli time|", abs(t_hit - t_star))


# ---------------------------------------------------------------------------------------------
# a body sliding along a wall 0.1 mm away: certified by the sweep test, no false violation

def test_parallel_wall_holds_throughout(kernels):
    k = kernels("tracked_car")
    walls = np.array([[-5.0, -0.2 - 1e-4, 5.0, -0.2 - 1e-4]])  # 0.1 mm right of the body
    x0 = np.array([0.0, 0.0, 0.0])
    ts = np.linspace(0.0, 1.0, 101)
    assert (k.margins("forward_straight", k.flow("forward_straight", np.tile(x0, (101, 1)), ts),
                      walls) > 0).all()
    assert k.time_to_violation("forward_straight", x0, 1.0, walls) == (1.0, -1)
