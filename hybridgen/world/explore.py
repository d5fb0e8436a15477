"""Exploring a maze with no map: sensing, a memory of walls, and an optimistic cost-to-go.

The paper's supervisor minimises the distance to its goal and sees walls only within its horizon,
so in a serpentine or a dead end it stalls in a local minimum. An :class:`Explorer` keeps every
wall the car has seen (walls within ``range`` metres and in line of sight of a body corner or its
centre; a sight line that touches another wall, at its end, at a post or along it, is blocked)
and computes the cost-to-go: the shortest-path distance to the goal over those walls, with
unknown space assumed open (Dijkstra on a grid, recomputed when new walls appear). The grid goes to
the kernels as run-time data, where a model's running cost reads it as ``cost_to_go(x, y)``; the
trace search itself is unchanged. With ``heading`` the cost-to-go is heading-aware instead
(:mod:`hybridgen.world.heading`), over a window round the car, read as ``cost_to_go(x, y, theta)``.
"""

import math

import numpy as np

from hybridgen.geometry import point_segment_distance, pose_corners, segments_meet, wall_distance_boxes
from hybridgen.kernels.fields import grid_field
from hybridgen.world.heading import HeadingField

__all__ = ["Explorer"]

_SIGHT_CHUNK = 32  # fresh walls tested at once: bounds the arrays of sight lines x occluders


def _point_segment_distance(px, py, walls):
    """Distances from points (arrays) to every wall: shape (points, walls)."""
    return point_segment_distance(px[:, None], py[:, None], *(walls[None, :, k] for k in range(4)))


class Explorer:
    """Sensing, wall memory and the optimistic shortest path of one run.

    Parameters
    ----------
    walls : ndarray (n, 4)
        The true walls (what the sensor can see), m.
    bounds : tuple
        (xmin, ymin, xmax, ymax) of the region to plan in, m.
    goal : tuple
        Goal position (x, y), m.
    body : Body
        The car's rectangle: the path keeps half its width plus ``clearance`` from known walls.
    sense_range : float or None
        Walls farther than this (m) are not seen; None means the whole map is known from the start.
    resolution, clearance : float
        Grid step, and the extra clearance (beyond half the body's width) the path prefers, m.
    heading : dict, optional
        Make the cost-to-go heading-aware: ``radius`` (m, the least turning radius), ``window``
        (m, the side of the square round the car it covers), ``cusp`` (m, the cost of a stop
        between forward and reverse), ``inflate`` (m kept from known walls), ``tolerance`` (m, of
        the goal).
    """

    def __init__(self, walls, bounds, goal, body, sense_range=2.5, resolution=0.1, clearance=0.1,
                 samples=6, heading=None):
        self.walls = np.asarray(walls, dtype=float)
        self.goal = (float(goal[0]), float(goal[1]))
        self.body = body
        self.range = sense_range
        self.h = float(resolution)
        self.inflate = body.width / 2 + clearance
        self.samples = samples
        xmin, ymin, xmax, ymax = bounds
        self.x0, self.y0 = xmin, ymin
        self.nx = max(2, int(math.ceil((xmax - xmin) / self.h)) + 1)
        self.ny = max(2, int(math.ceil((ymax - ymin) / self.h)) + 1)
        gx, gy = np.meshgrid(xmin + self.h * np.arange(self.nx), ymin + self.h * np.arange(self.ny), indexing="ij")
        self.cx, self.cy = gx.ravel(), gy.ravel()
        self.blocked = np.zeros(self.nx * self.ny, dtype=bool)   # near a known wall: costly
        self.hard = np.zeros(self.nx * self.ny, dtype=bool)      # on a known wall: impassable
        self.seen = np.zeros(len(self.walls), dtype=bool)
        self._field = self._last = None  # the cost-to-go, and the one computed last (see distance)
        self.heading, self._window = None, None  # the lattice, and (field, centre) of its last window
        if heading is not None:
            self.heading = HeadingField(bounds, body, heading["radius"], resolution, cusp=heading["cusp"],
                                        inflate=heading["inflate"])
            self.window_m, self.tolerance = float(heading["window"]), float(heading["tolerance"])
        if sense_range is None:
            self.seen[:] = True
            self._block(self.walls)

    @property
    def known_walls(self):
        """The walls seen so far (n x 4)."""
        return self.walls[self.seen]

    # ---- sensing -----------------------------------------------------------------------------
    def sense(self, pose):
        """Add the walls visible from the body at ``pose`` (x, y, theta); True when any is new."""
        if self.range is None or not len(self.walls):
            return False
        x, y, th = pose
        mid = self.body.length / 2 - self.body.rear_offset
        eyes = pose_corners(list(self.body.corners) + [(mid, 0.0)], x, y, th)
        near = np.nonzero(_point_segment_distance(np.array([x]), np.array([y]), self.walls)[0]
                          <= self.range + self.body.radius)[0]
        fresh = near[~self.seen[near]]
        if not len(fresh):
            return False
        found = np.concatenate([self._visible(chunk, near, eyes)
                                for chunk in np.array_split(fresh, math.ceil(len(fresh) / _SIGHT_CHUNK))])
        if not len(found):
            return False
        self.seen[found] = True
        self._block(self.walls[found])
        self._field = self._window = None
        return True

    def _visible(self, fresh, near, eyes):
        """Give the walls of ``fresh`` (indices) that some eye (rows of ``eyes``, m) sees a sample
        point of: a sight line within range that meets none of the other walls of ``near``
        (touching blocks)."""
        w = self.walls[fresh]
        ts = np.linspace(0.0, 1.0, self.samples)
        px = (w[:, 0, None] + ts * (w[:, 2] - w[:, 0])[:, None])[:, None, :, None]  # wall, eye, sample, occluder
        py = (w[:, 1, None] + ts * (w[:, 3] - w[:, 1])[:, None])[:, None, :, None]
        ex, ey = (eyes[:, k][None, :, None, None] for k in (0, 1))
        occluders = self.walls[near].T[:, None, None, None, :]
        other = (near[None, :] != fresh[:, None])[:, None, None, :]
        blocked = (segments_meet(ex, ey, px, py, *occluders) & other).any(axis=3)
        in_range = np.hypot(px - ex, py - ey)[..., 0] <= self.range
        return fresh[(in_range & ~blocked).any(axis=(1, 2))]

    def _block(self, walls):
        blocked, hard = self.blocked.reshape(self.nx, self.ny), self.hard.reshape(self.nx, self.ny)  # views
        for box, d in wall_distance_boxes(self.x0, self.y0, self.h, (self.nx, self.ny), walls,
                                          max(self.inflate, 0.75 * self.h)):
            blocked[box] |= d < self.inflate
            hard[box] |= d < 0.75 * self.h
        if self.heading is not None:
            self.heading.add_walls(walls)

    # ---- planning ----------------------------------------------------------------------------
    def _cell(self, x, y):
        i = min(self.nx - 1, max(0, int(round((x - self.x0) / self.h))))
        j = min(self.ny - 1, max(0, int(round((y - self.y0) / self.h))))
        return i * self.ny + j

    def _open_near(self, cell):
        if not self.hard[cell]:
            return cell
        free = np.nonzero(~self.hard)[0]
        d = np.hypot(self.cx[free] - self.cx[cell], self.cy[free] - self.cy[cell])
        return int(free[np.argmin(d)]) if len(free) else cell

    def distance(self, x, y, last=False):
        """Give the cost-to-go (m) at (x, y), from the nearest grid point; ``last``: of the field
        computed last, without bringing it up to date with walls seen since (when there is one)."""
        values = (self._last if last and self._last is not None else self.field())[0]  # _field, when set, is _last
        return float(values.ravel()[self._cell(x, y)])

    def field(self):
        """Give the cost-to-go grid ``(values, (x0, y0), step)`` for ``Environment(field=...)``.

        Values are shortest-path lengths (m) to the goal over the walls seen so far, unknown space
        counted as open: 8-neighbour Dijkstra where cells on a wall are impassable and cells
        within ``clearance`` plus half the body's width of one cost five times as much to cross.
        Cells that cannot reach the goal get the largest finite value plus 1 m.
        """
        if self._field is None:
            hard = self.hard.reshape(self.nx, self.ny)
            penalty = (1.0 + 4.0 * self.blocked).reshape(self.nx, self.ny)
            dist = grid_field(hard, penalty, self._open_near(self._cell(*self.goal)), self.h)
            finite = np.isfinite(dist)
            dist[~finite] = (dist[finite].max() if finite.any() else 0.0) + 1.0
            self._field = self._last = (dist.reshape(self.nx, self.ny), (self.x0, self.y0), self.h)
        return self._field

    # ---- heading-aware ---------------------------------------------------------------------------
    def window_stale(self, x, y):
        """True when the heading-aware window is missing, out of date with the walls, or its centre
        lies more than a quarter of its side from (x, y) (m)."""
        if self._window is None:
            return True
        cx, cy = self._window[1]
        return max(abs(x - cx), abs(y - cy)) > self.window_m / 4

    def heading_field(self, x, y):
        """Give the heading-aware cost-to-go ``(values, (x0, y0), step)`` over the window round
        (x, y) (m), for ``Environment(field=...)``: values (headings x nx x ny, m) of the better of
        driving on forward or in reverse, its border valued by :meth:`field`.

        A pose the lattice gives no value (the body across a known wall at that heading, or cut off
        from the goal) takes the best heading of its cell plus ``cusp``: the search's own poses lie
        between the lattice's, and read the poses round them, which in a tight passage are often of
        headings the body does not fit at; a cliff there would leave the search no slope to
        follow. A cell with no valued heading gets the largest finite value plus 1 m."""
        if self.window_stale(x, y):
            values, origin, step = self.heading.window(self.goal, self.tolerance, (x, y), self.window_m / 2,
                                                       self.field()[0])
            best = values.min(axis=0)
            finite = np.isfinite(best)
            top = (best[finite].max() if finite.any() else 0.0) + 1.0
            cell = np.where(finite, best, np.inf).min(axis=0)
            fill = np.where(np.isfinite(cell), cell + self.heading.cusp, top)
            best = np.where(finite, best, fill[None])
            self._window = ((np.ascontiguousarray(best), origin, step), (x, y))
        return self._window[0]
