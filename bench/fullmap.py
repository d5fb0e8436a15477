"""The full-map reference of issue 14: OMPL's planners over a Reeds-Shepp state space, the true walls.

A car with the whole map drives the shortest collision-free path of a Reeds-Shepp car (arcs of the
least turning radius and straight pieces, forward and reverse). The tracked car's modes are exactly
that (curvature in {-2, 0, 2} 1/m, so radius 0.5 m, speed +-1 m/s, a stop between forward and
reverse). The wheeled car's curvature is a state limited to 3 1/m that it may also change while
stopped, so it can follow a Reeds-Shepp path of radius 1/3 m by stopping to steer at each change
of curvature, and the shortest such path is no longer than its own. A Dubins space would forbid
reverse, so "Dubins with reverse" is the Reeds-Shepp car for both models. The reference time is
the path's length at the speed (1 m/s), with no time for the stops: OMPL's path after its budget
approaches the shortest one from above, and the stops make the car's own time longer.

The collision check is this module's own: the body rectangle as a Shapely polygon against the
walls as line strings (touching counts). OMPL checks states along a motion only every
``resolution`` of the space's extent (about 2 cm), so it plans with the walls thickened by
:data:`MARGIN`, and the path it gives is checked again here against the true walls every 1 cm
before it is used; the reference is therefore a little longer than the shortest true path.
Needs the ``bench`` extra (``pip install -e '.[bench]'``: ompl, shapely).
"""

import math

import numpy as np
import shapely

__all__ = ["RADIUS", "MARGIN", "Footprint", "plan", "path_clear"]

RADIUS = {"tracked_car": 0.5, "wheeled_car": 1.0 / 3.0}  # m: 1 / the largest curvature of each model
SPEED = 1.0  # m/s, both models' |v|
MARGIN = 0.02  # m kept from the walls while planning (OMPL checks motions at discrete states)
HEADINGS = 16  # goal states: each goal point at this many headings (the goal has no heading)
RINGS = ((0.0, 1), (0.5, 8), (0.93, 16))  # goal points: (share of the tolerance, points) on each ring


class Footprint:
    """The car's rectangle against the true walls: :meth:`clear` says whether a pose is collision free.

    Parameters
    ----------
    walls : ndarray (n, 4)
        x1, y1, x2, y2 (m).
    body : Body
        The model's body (length, width, rear_offset; the pose is the rear axle's).
    margin : float
        Keep this much (m) from every wall (the walls are thickened by it).
    """

    def __init__(self, walls, body, margin=0.0):
        self.walls = shapely.MultiLineString([[(w[0], w[1]), (w[2], w[3])] for w in np.asarray(walls, float)])
        if margin > 0:
            self.walls = self.walls.buffer(margin)
        shapely.prepare(self.walls)
        back, front, half = -body.rear_offset, body.length - body.rear_offset, body.width / 2
        self.local = np.array([(back, -half), (front, -half), (front, half), (back, half)])

    def polygons(self, poses):
        """Shapely polygons of the body at an (N, 3) array of poses (x, y, theta)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        wx = poses[:, 0:1] + c * self.local[:, 0] - s * self.local[:, 1]
        wy = poses[:, 1:2] + s * self.local[:, 0] + c * self.local[:, 1]
        return shapely.polygons(np.stack([wx, wy], axis=-1))

    def clear(self, x, y, theta):
        """True when the body at (x, y, theta) meets no wall."""
        return not self.walls.intersects(self.polygons([(x, y, theta)])[0])

    def clearance(self, poses):
        """The smallest distance (m) from the body at any of ``poses`` to a wall; 0 where it touches."""
        return float(np.min(shapely.distance(self.polygons(poses), self.walls)))


def path_clear(footprint, poses):
    """True when the body meets no wall at any of ``poses`` (N x 3)."""
    return not np.any(shapely.intersects(footprint.polygons(poses), footprint.walls))


_SEEDED = []


def _seed(ou, seed):
    """Seed OMPL's generator; OMPL takes a seed only before its first random number in a process."""
    if not _SEEDED:
        ou.RNG.setSeed(seed)
        _SEEDED.append(seed)


def _wrap(angle):
    """``angle`` (rad) in [-pi, pi), the range of OMPL's SO(2)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _goal_poses(case):
    """Poses (x, y, theta) that stand for the goal: points of the tolerance disc, every heading."""
    out = []
    for share, points in RINGS:
        for k in range(points):
            a, r = 2 * math.pi * k / points, share * case.tolerance
            x, y = case.goal[0] + r * math.cos(a), case.goal[1] + r * math.sin(a)
            out += [(x, y, _wrap(2 * math.pi * h / HEADINGS)) for h in range(HEADINGS)]
    return out


def _cusps(poses):
    """Changes between forward and reverse along a dense path (N x 3)."""
    step = np.diff(poses[:, :2], axis=0)
    along = step[:, 0] * np.cos(poses[:-1, 2]) + step[:, 1] * np.sin(poses[:-1, 2])
    signs = np.sign(along[np.abs(along) > 1e-9])
    return int(np.count_nonzero(np.diff(signs)))


def plan(case, body, radius, *, budget_s=5.0, planner="RRTstar", seed=1, resolution=0.002, first=False):
    """Give the shortest path OMPL finds for ``case`` (a :class:`~hybridgen.world.families.Case`).

    Parameters
    ----------
    body : Body
        The model's body.
    radius : float
        The Reeds-Shepp turning radius (m), see :data:`RADIUS`.
    budget_s : float
        Planning time (s): an optimising planner improves its path until then; with ``first`` the
        search stops at its first solution (a check that the goal is reachable) or at the budget.
    planner : str
        An OMPL geometric planner (``RRTstar``, ``BITstar``, ``RRTConnect``, ...).
    seed : int
        OMPL's random seed, taken by the first call in a process only (OMPL's rule); a search
        bounded by time repeats only as far as the machine's speed does.
    resolution : float
        Collision-check spacing along a motion, as a share of the space's extent.

    Returns
    -------
    dict
        ``found`` (an exact solution, checked again here at least every 1 cm), ``length`` (m), ``time_s`` (the
        length at the model's speed), ``cusps`` (forward/reverse changes), ``path`` (N x 3 poses).
        The path ends within the case's tolerance of the goal, as a run does (at one of the points
        of :data:`RINGS`, any heading).
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    _seed(ou, seed)
    fp, planned = Footprint(case.walls, body), Footprint(case.walls, body, MARGIN)
    space = ob.ReedsSheppStateSpace(radius)
    bounds = ob.RealVectorBounds(2)
    xmin, ymin, xmax, ymax = case.bounds
    bounds.setLow(0, xmin)
    bounds.setLow(1, ymin)
    bounds.setHigh(0, xmax)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: planned.clear(s.getX(), s.getY(), s.getYaw()))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(resolution)
    start = space.allocState()
    start.setX(case.start[0])
    start.setY(case.start[1])
    start.setYaw(_wrap(case.start[2]))
    goals = ob.GoalStates(info)
    for gx, gy, heading in _goal_poses(case):
        if planned.clear(gx, gy, heading):
            g = space.allocState()
            g.setX(gx)
            g.setY(gy)
            g.setYaw(heading)
            goals.addState(g)
    none = {"found": False, "length": math.nan, "time_s": math.nan, "cusps": 0, "path": None}
    if not goals.hasStates():
        return none
    goals.setThreshold(0.02)
    setup.addStartState(start)
    setup.setGoal(goals)
    algorithm = getattr(og, planner)(info)
    setup.setPlanner(algorithm)
    if first:
        objective = ob.PathLengthOptimizationObjective(info)
        objective.setCostThreshold(ob.Cost(math.inf))  # any solution satisfies: stop at the first
        setup.setOptimizationObjective(objective)
    solved = setup.solve(budget_s)
    if not solved or not setup.haveExactSolutionPath():
        return none
    path = setup.getSolutionPath()
    length = path.length()
    path.interpolate(max(2, int(math.ceil(length / 0.005)) + 1))  # OMPL spreads them unevenly: <= 1 cm apart
    poses = np.array([(s.getX(), s.getY(), s.getYaw()) for s in path.getStates()])
    if not path_clear(fp, poses):
        return none
    return {"found": True, "length": float(length), "time_s": float(length) / SPEED, "cusps": _cusps(poses),
            "path": poses}
