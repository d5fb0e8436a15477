"""Degenerate geometry against Shapely: the C margins, the NumPy twin and the swept-hull test.

Issue 15: a wall in line with a side of the car but beyond its end was taken for a collision.
The cases are the ones where a segment test takes a branch on an exact zero: walls in line with
each side (apart, touching at an end, overlapping), walls through corners, edge midpoints and the
centre, walls ending exactly on an edge, point walls; cars at cardinal headings on lattice
coordinates against unit-lattice walls; and every case again with the car turned by +-1e-12 rad,
where a branch that flips shows as a jump. The reference is Shapely on the same world
coordinates, with these rules (``safety`` 0):

- apart (Shapely: no intersection): the margin is Shapely's distance (to 1e-12) and never negative;
- penetrating (the body shrunk by 1e-9 still meets the wall): the margin is negative;
- touching (meets, but not the shrunk body): the margin lies in [-1e-9, 1e-12]; in an exact
  design (no extra rotation) it is exactly +0.0, the README's tolerance policy;
- no margin is ever -0.0.

The swept-hull test certifies an interval when the wall's distance to the convex hull of the body
at both ends exceeds ``stray + safety``: the NumPy one is checked directly against Shapely's hull,
the C one through ``time_to_violation`` of a straight drive past a wall 1e-9 m off the body's
side (the Lipschitz test cannot certify anything there, so the sweep test decides).

``tests/c/geometry_cases.h`` carries the body-frame cases to the C suite (``make sanitize``);
it is written by this module (``python tests/test_degenerate_geometry.py``) and a test here fails
when it is out of date.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from hybridgen.model.system import load_model
from hybridgen.reference.predictors import WallGeometry

from hg_reference import body_polygons, wall_geometry

ROOT = Path(__file__).resolve().parent.parent
C_CASES = ROOT / "tests" / "c" / "geometry_cases.h"
CARS = ("tracked_car", "wheeled_car")
STRAIGHT = {"tracked_car": "forward_straight", "wheeled_car": "hold_fwd"}

TOUCH = 1e-9        # Shapely's touching band (m)
DIST_TOL = 1e-12    # margin vs Shapely distance, apart (m)
GAPS = (0.05, 0.3, 1.0)
HEADINGS = (0.0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4, 0.3)
POSITIONS = ((0.5, 0.5), (7.5, 3.5), (15.5, 15.5))
TURNS = (0.0, 1e-12, -1e-12)  # the car turned by this much off the pose the walls were built for
T_CAP = 0.4         # s of a straight drive at 1 m/s in the swept-hull cases


# ---------------------------------------------------------------------------------------------
# the cases

def polygon_cases(vertices):
    """Walls at the degenerate places of a convex polygon (counter-clockwise vertices, n x 2).

    Gives (family, x1, y1, x2, y2) in the polygon's frame; the family names the place.
    """
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    cases = []

    def add(family, p, q):
        cases.append((family, float(p[0]), float(p[1]), float(q[0]), float(q[1])))

    normals = []
    for k in range(n):
        e = v[(k + 1) % n] - v[k]
        e = e / np.hypot(*e)
        normals.append(np.array([e[1], -e[0]]))  # outward
    centre = v.mean(axis=0)
    for k in range(n):
        a, b = v[k], v[(k + 1) % n]
        e = (b - a) / np.hypot(*(b - a))
        nrm, mid, third = normals[k], (a + b) / 2, a + (b - a) / 3
        side = f"side {k}"
        for g in GAPS:
            add(f"{side}: in line beyond its end, gap {g}", b + g * e, b + (g + 1) * e)
            add(f"{side}: in line before its start, gap {g}", a - (g + 1) * e, a - g * e)
            add(f"{side}: parallel outside, gap {g}", a - 0.5 * e + g * nrm, b + 0.5 * e + g * nrm)
            add(f"{side}: perpendicular from its midpoint, gap {g}", mid + g * nrm, mid + (g + 1) * nrm)
        add(f"{side}: in line, touching its end", b, b + e)
        add(f"{side}: in line, touching its start", a - e, a)
        add(f"{side}: in line, overlapping half", mid, b + e)
        add(f"{side}: in line, covering it", a - 0.5 * e, b + 0.5 * e)
        add(f"{side}: in line, inside it", a + (b - a) / 4, a + 3 * (b - a) / 4)
        add(f"{side}: the side itself", a, b)
        add(f"{side}: perpendicular, ending on its midpoint", mid, mid + nrm)
        add(f"{side}: perpendicular, through its midpoint", mid - 0.1 * nrm, mid + nrm)
        add(f"{side}: slanted, ending on it from outside", third, third + 0.6 * (nrm + e) / math.sqrt(2))
        add(f"{side}: ending on it from inside", third - 0.1 * nrm, third)
        add(f"{side}: a point wall on its midpoint", mid, mid)
        out = normals[k - 1] + nrm
        out = out / np.hypot(*out)  # outer bisector at vertex k
        along = np.array([-out[1], out[0]])
        corner = f"corner {k}"
        add(f"{corner}: touching it, outwards", a, a + out)
        add(f"{corner}: grazing it", a - 0.5 * along, a + 0.5 * along)
        add(f"{corner}: through it into the body", a + 0.5 * out, a - 0.1 * out)
        far = v[(k + n // 2) % n]
        add(f"{corner}: through it and vertex {(k + n // 2) % n}", a + 0.2 * (a - far), far + 0.2 * (far - a))
        add(f"{corner}: a point wall on it", a, a)
        add(f"{corner}: in line with side {k}, gap 0.3, outwards", a + 0.3 * out, a + 1.3 * out)
    for deg in (0, 30, 45, 90, 135):
        u = np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
        add(f"centre: through it at {deg} deg", centre - u, centre + u)
        add(f"centre: inside, at {deg} deg", centre - 0.05 * u, centre + 0.05 * u)
    add("centre: a point wall on it", centre, centre)
    return cases


def body_corners(body):
    """The body rectangle in the body frame, counter-clockwise from the back right corner."""
    back, front, half = -body.rear_offset, body.length - body.rear_offset, body.width / 2
    return np.array([(back, -half), (front, -half), (front, half), (back, half)])


def to_world(pose, pts):
    """Points (..., 2) of the frame posed at ``pose`` = (x, y, theta), in the world (the kernels' formula)."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    pts = np.asarray(pts, dtype=float)
    return np.stack([x + c * pts[..., 0] - s * pts[..., 1], y + s * pts[..., 0] + c * pts[..., 1]], axis=-1)


def world_cases(body):
    """(label, pose, wall, exact): every body-frame case at every position, heading and turn."""
    out = []
    cases = polygon_cases(body_corners(body))
    walls_body = np.array([c[1:] for c in cases]).reshape(-1, 2, 2)
    for px, py in POSITIONS:
        for th in HEADINGS:
            walls = to_world((px, py, th), walls_body).reshape(-1, 4)
            for turn in TURNS:
                pose = np.array([px, py, th + turn])
                for (family, *_), wall in zip(cases, walls):
                    out.append((f"{family} | pose ({px}, {py}, {th:.6g}{turn:+g})", pose, wall, turn == 0.0))
    return out


def lattice_cases():
    """(poses n x 3, exact n, walls m x 4): cardinal headings on a 0.1 m lattice over two cells each
    way (and turned by +-1e-12 rad), for each unit-lattice wall of those cells on its own."""
    poses, exact = [], []
    for turn in TURNS:
        for th in (0.0, math.pi / 2, math.pi, -math.pi / 2):
            for i in range(1, 20):
                for j in range(1, 20):
                    poses.append((round(0.1 * i, 10), round(0.1 * j, 10), th + turn))
                    exact.append(turn == 0.0)
    walls = ([[i, j, i + 1, j] for i in range(2) for j in range(3)]
             + [[i, j, i, j + 1] for i in range(3) for j in range(2)])
    return np.array(poses), np.array(exact), np.array(walls, dtype=float)


# ---------------------------------------------------------------------------------------------
# the rules

def inner_body(body):
    """The body with every side moved inwards by TOUCH: a wall that meets it penetrates."""
    from hybridgen.model.system import Body

    return Body(body.pose, body.length - 2 * TOUCH, body.width - 2 * TOUCH, body.rear_offset - TOUCH)


def reference(body, poses, geoms):
    """Shapely per case: (distance, meets, penetrates)."""
    polys = body_polygons(body, poses)
    return (shapely.distance(polys, geoms), shapely.intersects(polys, geoms),
            shapely.intersects(body_polygons(inner_body(body), poses), geoms))


def problems(m, d, hit, deep, exact, labels, cap=np.inf):
    """The broken rules of this module's docstring, one line per case (empty: all hold)."""
    out = []
    for mi, di, hi, de, ex, lab in zip(m, d, hit, deep, exact, labels):
        if mi == 0.0 and math.copysign(1.0, mi) < 0:
            out.append(f"{lab}: margin -0.0")
        elif not hi:
            if not (mi >= 0.0 and abs(mi - min(di, cap)) <= DIST_TOL):
                out.append(f"{lab}: apart by {di!r} (Shapely) but margin {mi!r}")
        elif de:
            if not mi < 0.0:
                out.append(f"{lab}: penetrating (Shapely) but margin {mi!r}")
        elif ex:
            if mi != 0.0:
                out.append(f"{lab}: touching exactly but margin {mi!r} (the tolerance policy wants +0.0)")
        elif not -TOUCH <= mi <= DIST_TOL:
            out.append(f"{lab}: touching to 1e-9 (Shapely) but margin {mi!r}")
    return out


def _report(found, total, what):
    assert not found, f"{len(found)} of {total} {what} break the rules:\n" + "\n".join(found[:30])


def _state(k, poses):
    """States (n, n_states) of ``k``'s model at ``poses`` (n, 3), the other states 0."""
    x = np.zeros((len(poses), len(k.model.states)))
    x[:, :3] = poses
    return x


def _collision_index(model, mode):
    return next(i for i, v in enumerate(model.mode(mode).invariants) if v.is_collision)


# ---------------------------------------------------------------------------------------------
# margins: C and NumPy

@pytest.fixture(scope="module")
def cases(models):
    """world_cases of the cars' body (both cars have the paper's 0.7 m x 0.4 m rectangle)."""
    body = models("tracked_car").body
    assert all(models(n).body == body for n in CARS)
    found = world_cases(body)
    poses = np.array([c[1] for c in found])
    geoms = shapely.linestrings(np.array([c[2] for c in found]).reshape(-1, 2, 2))
    return found, poses, reference(body, poses, geoms)


def test_the_issue_probe_gives_the_true_distance(kernels):
    """A wall on the line of the front edge, 0.3 m beyond its end: Shapely's 0.3 m, not -0.0."""
    k = kernels("wheeled_car")
    wall = np.array([[1.0, 1.0, 2.0, 1.0]])
    pose = np.array([0.5, 0.5, math.pi / 2])
    d = shapely.distance(body_polygons(k.model.body, pose[None, :])[0], wall_geometry(wall))
    assert abs(k.margins("hold_stop", np.r_[pose, 0.0], wall)[0] - d) <= DIST_TOL
    assert abs(WallGeometry(k.model.body, wall).margin(*pose) - d) <= DIST_TOL


@pytest.mark.parametrize("name", CARS)
def test_c_margins_of_degenerate_walls_match_shapely(kernels, cases, name):
    k = kernels(name)
    found, poses, (d, hit, deep) = cases
    mode = STRAIGHT[name]
    j = _collision_index(k.model, mode)
    x = _state(k, poses)
    m = np.array([k.margins(mode, xi, c[2][None, :])[j] for xi, c in zip(x, found)])
    cap = k.environment(np.zeros((0, 4))).clearance_cap
    _report(problems(m, d, hit, deep, [c[3] for c in found], [c[0] for c in found], cap), len(found),
            f"{name} C margins")
    assert hit.sum() > 1000 and (~hit).sum() > 1000 and deep.sum() > 500, (hit.sum(), deep.sum())


def test_numpy_margins_of_degenerate_walls_match_shapely(models, cases):
    body = models("tracked_car").body
    found, poses, (d, hit, deep) = cases
    m = np.array([WallGeometry(body, c[2][None, :], clearance_cap=np.inf).margin(*c[1]) for c in found])
    _report(problems(m, d, hit, deep, [c[3] for c in found], [c[0] for c in found]), len(found),
            "NumPy margins")


def _lattice_reference(body, poses, exact, walls):
    """Shapely's (distance, meets, penetrates), exact flags and labels of every (pose, wall) pair,
    wall by wall."""
    d, hit, deep = np.concatenate([reference(body, poses, wall_geometry(w)) for w in walls], axis=1)
    labels = [f"lattice pose {p.tolist()}, wall {w.tolist()}" for w in walls for p in poses]
    return d, hit.astype(bool), deep.astype(bool), np.tile(exact, len(walls)), labels


@pytest.mark.parametrize("name", CARS)
def test_c_margins_on_the_lattice_match_shapely(kernels, name):
    """Cardinal headings on a 0.1 m lattice against each unit-lattice wall."""
    k = kernels(name)
    poses, exact, walls = lattice_cases()
    mode = STRAIGHT[name]
    j = _collision_index(k.model, mode)
    m = np.concatenate([k.margins(mode, _state(k, poses), w[None, :])[:, j] for w in walls])
    d, hit, deep, exact, labels = _lattice_reference(k.model.body, poses, exact, walls)
    cap = k.environment(np.zeros((0, 4))).clearance_cap
    _report(problems(m, d, hit, deep, exact, labels, cap), len(m), f"{name} lattice cases")
    assert (~hit).sum() > 40000 and deep.sum() > 4000 and (hit & ~deep).sum() > 1000, ((~hit).sum(), deep.sum())


def test_numpy_margins_on_the_lattice_match_shapely(models):
    body = models("tracked_car").body
    poses, exact, walls = lattice_cases()
    m = np.concatenate([[WallGeometry(body, w[None, :], clearance_cap=np.inf).margin(*p) for p in poses]
                        for w in walls])
    d, hit, deep, exact, labels = _lattice_reference(body, poses, exact, walls)
    _report(problems(m, d, hit, deep, exact, labels), len(m), "NumPy lattice cases")


def test_exact_touching_that_rounds_below_zero_holds_with_no_safety(kernels):
    """The README's tolerance policy: touching within rounding is a margin of exactly 0."""
    k = kernels("tracked_car")
    body = k.model.body
    # a wall grazing the front right corner of a car heading north: Shapely finds them apart by
    # 0.0, and the clearance, computed in the body frame, comes out as -5.6e-17 (issue 15)
    pose = np.array([0.5, 0.5, math.pi / 2])
    corner = np.array([body.length - body.rear_offset, -body.width / 2])
    along = np.array([1.0, 1.0]) / math.sqrt(2)
    wall = to_world(pose, [corner - 0.5 * along, corner + 0.5 * along]).reshape(1, 4)
    assert shapely.distance(body_polygons(body, pose[None, :])[0], wall_geometry(wall)) == 0.0
    m = k.margins("stop", pose, wall)[0]
    assert m == 0.0 and math.copysign(1.0, m) > 0, m
    assert WallGeometry(body, wall).margin(*pose) == 0.0
    assert k.time_to_violation("stop", pose, 1.0, wall) == (1.0, -1)  # holds: touching is allowed
    assert k.margins("stop", pose, k.environment(wall, safety=1e-3))[0] == -1e-3


# ---------------------------------------------------------------------------------------------
# the swept-hull test

def sweep_pairs():
    """(label, pose_a, pose_b): straight drives, a sideways shift and turns, at several headings."""
    pairs = []
    for th in HEADINGS:
        for turn in TURNS:
            a = np.array([0.5, 0.5, th + turn])
            fwd, left = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
            pairs.append((f"straight 0.4 m at {th:.6g}{turn:+g}", a, np.r_[a[:2] + 0.4 * fwd, a[2]]))
            pairs.append((f"sideways 0.1 m at {th:.6g}{turn:+g}", a, np.r_[a[:2] + 0.1 * left, a[2]]))
            pairs.append((f"turn 0.2 rad at {th:.6g}{turn:+g}", a, np.r_[a[:2] + 0.3 * fwd, a[2] + 0.2]))
    return pairs


def hull_vertices(body, pose_a, pose_b):
    """The convex hull of the body at both poses (Shapely), counter-clockwise, no repeated vertex."""
    hull = shapely.convex_hull(shapely.union(*body_polygons(body, np.array([pose_a, pose_b]))))
    return np.asarray(shapely.get_coordinates(shapely.orient_polygons(hull)))[:-1]


def test_numpy_sweep_certifies_exactly_what_shapely_clears(models):
    """sweep_is_clear certifies a wall farther than stray + safety from the hull (Shapely), and no
    wall nearer or cutting into it; touching, to 1e-9, may go either way (touching holds)."""
    body = models("tracked_car").body
    found = []
    total = 0
    for label, a, b in sweep_pairs():
        hull = hull_vertices(body, a, b)
        region, inner = Polygon(hull), Polygon(hull).buffer(-TOUCH, join_style="mitre")
        for family, *wall in polygon_cases(hull):
            g = wall_geometry(wall)
            d = -1.0 if shapely.intersects(inner, g) else shapely.distance(region, g)
            for stray, safety in ((0.0, 0.0), (0.01, 0.03)):
                total += 1
                got = WallGeometry(body, [wall], safety=safety).sweep_is_clear(a, b, stray)
                need = stray + safety
                if d > need + TOUCH and not got:
                    found.append(f"{label} | {family}: {d!r} m from the hull, need {need}, not certified")
                elif d < need - TOUCH and got:
                    found.append(f"{label} | {family}: {d!r} m from the hull (-1: inside), need {need}, "
                                 "but certified")
    _report(found, total, "NumPy sweep cases")


def slide_wall(body):
    """A wall 1e-9 m off the body's left side, 10 m long, in the body frame (2 x 2)."""
    return [(-5.0, body.width / 2 + 1e-9), (5.0, body.width / 2 + 1e-9)]


def straight_cases(body):
    """(family, wall) in the frame of the start pose for a 0.4 m straight drive along x, beside a
    wall 1e-9 m off the left side: the families of the hull, the rectangle the drive sweeps."""
    back, front, half = -body.rear_offset, body.length - body.rear_offset + T_CAP, body.width / 2
    return [c for c in polygon_cases([(back, -half), (front, -half), (front, half), (back, half)])
            if not c[0].startswith(("side 2:", "corner 2:", "corner 3:"))]  # the slide wall's side


def test_c_sweep_certifies_drives_past_degenerate_walls(kernels, models):
    """time_to_violation of a straight drive: no violation where Shapely finds the swept region
    apart from the wall; else the first contact, to the scan's resolution. (A wall the body only
    touches, never cuts into, is left out: touching holds, but may not be certified.)"""
    body = models("tracked_car").body
    shrunk = inner_body(body)
    slide_local = slide_wall(body)
    ts = np.linspace(0.0, T_CAP, 2001)
    found, total, decided = [], 0, 0
    for name in CARS:
        k = kernels(name)
        mode = STRAIGHT[name]
        j = _collision_index(k.model, mode)
        for th in HEADINGS:
            for turn in TURNS:
                x0 = _state(k, np.array([[0.5, 0.5, th + turn]]))[0]
                frame = (0.5, 0.5, th)
                slide = to_world(frame, slide_local).reshape(4)
                poses = k.flow(mode, np.repeat(x0[None, :], len(ts), 0), ts)[:, :3]
                swept, inner = body_polygons(body, poses), body_polygons(shrunk, poses)
                region = shapely.convex_hull(shapely.union(swept[0], swept[-1]))  # a straight drive
                for family, *local in straight_cases(body):
                    xy = to_world(frame, np.reshape(local, (2, 2))).reshape(4)
                    wall = wall_geometry(xy)
                    total += 1
                    label = f"{name} heading {th:.6g}{turn:+g} | {family}"
                    hit, deep = shapely.intersects(swept, wall), shapely.intersects(inner, wall)
                    t_hit, which = k.time_to_violation(mode, x0, T_CAP, np.array([slide, xy]))
                    if not hit.any():
                        if shapely.distance(region, wall) > TOUCH:
                            decided += 1
                            if (t_hit, which) != (T_CAP, -1):
                                found.append(f"{label}: swept region apart, but ({t_hit!r}, {which})")
                    elif deep[0]:
                        decided += 1
                        if not (t_hit == 0.0 and which == j):
                            found.append(f"{label}: penetrating at the start, but ({t_hit!r}, {which})")
                    elif deep.any():
                        decided += 1  # touches first, then cuts in: the violation starts at the contact
                        first, step = ts[np.argmax(hit)], ts[1] - ts[0]
                        if not (which == j and first - step - 1e-6 <= t_hit <= first + 1e-6):
                            found.append(f"{label}: first contact at {first:.4f} s, but ({t_hit!r}, {which})")
    _report(found, total, "C sweep cases")
    assert decided > 0.6 * total, (decided, total)


# ---------------------------------------------------------------------------------------------
# the C suite's copy of the cases

def sweep_reference(body, wall, ts):
    """Shapely's answer for a straight drive at 1 m/s along x from the pose (0, 0, 0) past ``wall``
    (and the slide wall): (kind, t): 0 apart throughout, 1 touching only, 2 penetrating at the start,
    3 penetrating from the first contact at t (s, to the resolution of ``ts``)."""
    poses = np.c_[ts, np.zeros((len(ts), 2))]
    g = wall_geometry(wall)
    hit = shapely.intersects(body_polygons(body, poses), g)
    deep = shapely.intersects(body_polygons(inner_body(body), poses), g)
    if not hit.any():
        region = shapely.convex_hull(shapely.union(*body_polygons(body, poses[[0, -1]])))
        return (0, T_CAP) if shapely.distance(region, g) > TOUCH else (1, T_CAP)
    if deep[0]:
        return 2, 0.0
    return (3, float(ts[np.argmax(hit)])) if deep.any() else (1, T_CAP)


def _c_numbers(values):
    return ", ".join(repr(float(v)) for v in values)


def c_case_table(body, models):
    """The text of tests/c/geometry_cases.h: the body-frame cases with Shapely's answers."""
    poly, inner = (body_polygons(b, [(0.0, 0.0, 0.0)])[0] for b in (body, inner_body(body)))
    rows = []
    for family, *wall in polygon_cases(body_corners(body)):
        g = wall_geometry(wall)
        kind = (0 if not shapely.intersects(poly, g) else 2 if shapely.intersects(inner, g) else 1)
        rows.append(f"    {{{{{_c_numbers(wall)}}}, {kind}, "
                    f"{repr(float(shapely.distance(poly, g)))}, \"{family}\"}},")
    ts = np.linspace(0.0, T_CAP, 2001)
    sweeps = []
    for family, *wall in straight_cases(body):
        kind, t_ref = sweep_reference(body, wall, ts)
        if kind != 1:  # touching only: holds, but need not be certified
            sweeps.append(f"    {{{{{_c_numbers(wall)}}}, {kind}, {t_ref!r}, \"{family}\"}},")
    poses = [f"    {{{px!r}, {py!r}, {th!r}}}," for px, py in POSITIONS for th in HEADINGS]
    names = ", ".join(f'"{m.name}"' for m in models)
    straight = ", ".join(str([md.name for md in m.modes].index(STRAIGHT[m.name])) for m in models)
    return "\n".join([
        "/* geometry_cases.h: degenerate walls for the C suite's degenerate_geometry group.",
        " * Written by tests/test_degenerate_geometry.py (run it to rewrite this file; a test fails when",
        " * it is out of date). Do not edit by hand.",
        " *",
        f" * The body: length {body.length!r}, width {body.width!r}, rear offset {body.rear_offset!r} m, "
        "the body of the models below.",
        " * GEOMETRY_CASES: a wall x1, y1, x2, y2 in the body frame (x along the heading, origin at the",
        " * pose point), Shapely's kind (0 apart, 1 touching, 2 penetrating by more than 1e-9 m) and",
        " * distance (m). The suite moves every case to every pose of GEOMETRY_POSES, and turned by",
        " * +-1e-12 rad.",
        f" * GEOMETRY_SWEEPS: a straight drive of {T_CAP!r} s at 1 m/s along x (the model's mode",
        " * GEOMETRY_STRAIGHT) from the pose, beside GEOMETRY_SLIDE 1e-9 m off the left side and past the wall",
        " * given in the start's body frame: Shapely's kind (0 apart throughout, 2 penetrating at the",
        f" * start, 3 penetrating from the first contact at t, to {ts[1] - ts[0]:.1e} s) and t (s). */",
        f"#define GEOMETRY_N_CASES {len(rows)}",
        f"#define GEOMETRY_N_SWEEPS {len(sweeps)}",
        f"#define GEOMETRY_N_POSES {len(poses)}",
        f"#define GEOMETRY_N_MODELS {len(models)}",
        f"#define GEOMETRY_T_CAP {T_CAP!r}",
        f"#define GEOMETRY_T_STEP {float(ts[1] - ts[0])!r}",
        f"static const char *const GEOMETRY_MODELS[GEOMETRY_N_MODELS] = {{{names}}};",
        f"static const int GEOMETRY_STRAIGHT[GEOMETRY_N_MODELS] = {{{straight}}};",
        f"static const double GEOMETRY_SLIDE[4] = {{{_c_numbers(np.ravel(slide_wall(body)))}}};",
        "typedef struct {",
        "    double wall[4];",
        "    int kind;",
        "    double value;  /* distance (m) of a case, t (s) of a sweep */",
        "    const char *family;",
        "} geometry_case;",
        "static const geometry_case GEOMETRY_CASES[GEOMETRY_N_CASES] = {",
        *rows, "};",
        "static const geometry_case GEOMETRY_SWEEPS[GEOMETRY_N_SWEEPS] = {",
        *sweeps, "};",
        "static const double GEOMETRY_POSES[GEOMETRY_N_POSES][3] = {",
        *poses, "};", ""])


def _c_table_now():
    models = [load_model(ROOT / "examples" / "models" / f"{n}.yaml") for n in CARS]
    assert all(m.body == models[0].body for m in models)
    assert all([s.name for s in m.states[:3]] == list(m.body.pose) for m in models)
    return c_case_table(models[0].body, models)


def test_c_suite_cases_are_up_to_date():
    assert C_CASES.read_text() == _c_table_now(), (
        f"{C_CASES.relative_to(ROOT)} is out of date: run `python tests/test_degenerate_geometry.py`")


if __name__ == "__main__":
    C_CASES.write_text(_c_table_now())
    print(f"wrote {C_CASES}")
