"""A heading-aware cost-to-go: shortest path lengths over (x, y, heading) for a car that drives
arcs and straights forward and in reverse, on the walls seen so far (issue 14, a prototype).

The (x, y) cost-to-go of :class:`~hybridgen.world.explore.Explorer` is a distance for a disc: it
leads the car into places it cannot turn in. This field is the one Hybrid A* (Dolgov et al.)
searches: a lattice of poses (grid cells times ``headings`` heading bins, times the direction of
travel) joined by the car's motion primitives (arcs of the least turning radius turning one heading
bin, and a straight step, forward and reverse, a stop of ``cusp`` metres between the two
directions, as the models' δ asks), each end pose rounded to the nearest lattice pose. A pose is
free when the body rectangle at it, grown by ``inflate``, covers no cell on a known wall. The field
is computed backwards from the goal (every pose within the tolerance, any heading) by Dijkstra.

Over the whole of a large maze that is too slow for a decision (``bench/tight.py`` measures it);
:meth:`HeadingField.window` computes it over a square round the car instead, its edge valued by
the (x, y) cost-to-go, which keeps the cost bounded whatever the maze's size. The Explorer hands
the window to the kernels as heading layers, read by a running cost's ``cost_to_go(x, y, theta)``.
"""

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from hybridgen.geometry import wall_distance_boxes

__all__ = ["HeadingField"]


class HeadingField:
    """The lattice of one car on one map.

    Parameters
    ----------
    bounds : tuple
        (xmin, ymin, xmax, ymax) of the region, m.
    body : Body
        The car's rectangle (length, width, rear_offset; poses are the rear axle's).
    radius : float
        Least turning radius (m): 1 / the largest curvature of the model's modes.
    resolution : float
        Grid step (m).
    headings : int
        Heading bins over a full turn.
    cusp : float
        Cost (m) of a change between forward and reverse (the stop δ puts between them).
    inflate : float
        Clearance (m) the body keeps from known walls.
    """

    def __init__(self, bounds, body, radius, resolution=0.1, headings=16, cusp=0.5, inflate=0.05):
        self.bounds, self.body, self.radius = tuple(bounds), body, float(radius)
        self.h, self.k, self.cusp, self.inflate = float(resolution), int(headings), float(cusp), float(inflate)
        xmin, ymin, xmax, ymax = self.bounds
        self.nx = int(math.ceil((xmax - xmin) / self.h)) + 1
        self.ny = int(math.ceil((ymax - ymin) / self.h)) + 1
        self.primitives = self._primitives()
        self.footprints = [self._footprint(2 * math.pi * q / self.k) for q in range(self.k)]

    # ---- the lattice ---------------------------------------------------------------------------
    def _primitives(self):
        """Per heading bin: (di, dj, dq, length m) of the forward moves (reverse: the same negated)."""
        turn = 2 * math.pi / self.k
        arc = self.radius * turn  # length of an arc turning one bin
        out = []
        for q in range(self.k):
            th = q * turn
            moves = []
            for side in (-1, 1):  # right, left: the rear axle's end point of an arc of one bin
                dx = self.radius * (math.sin(th + side * turn) - math.sin(th)) * side
                dy = -self.radius * (math.cos(th + side * turn) - math.cos(th)) * side
                moves.append((dx, dy, side, arc))
            step = max(arc, 1.5 * self.h)
            moves.append((step * math.cos(th), step * math.sin(th), 0, step))
            # each end rounded to the nearest cell; the cost is never less than the rounded move
            rounded = [(int(round(dx / self.h)), int(round(dy / self.h)), dq, length) for dx, dy, dq, length in moves]
            out.append([(di, dj, dq, max(length, self.h * math.hypot(di, dj))) for di, dj, dq, length in rounded])
        return out

    def _footprint(self, theta):
        """Grid offsets (di, dj) whose cell centres the body covers at heading ``theta``, grown by ``inflate``.

        With the cells within half a cell's diagonal of a wall counted as on it, a body across a
        wall always covers one; one that keeps ``inflate`` from every wall covers none (a guide for
        the search, which checks the body against the walls exactly).
        """
        b, grow = self.body, self.inflate
        back, front, half = -b.rear_offset - grow, b.length - b.rear_offset + grow, b.width / 2 + grow
        r = int(math.ceil(max(abs(back), front, half) * 1.5 / self.h))
        di, dj = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
        px, py = di * self.h, dj * self.h
        along = px * math.cos(theta) + py * math.sin(theta)
        across = -px * math.sin(theta) + py * math.cos(theta)
        return (along >= back) & (along <= front) & (np.abs(across) <= half)

    def occupied(self, walls, box=None):
        """Cells within half a cell of a wall of ``walls`` (n x 4, m): bool over the cells
        ``box`` = (i0, j0, i1, j1) (default all)."""
        i0, j0, i1, j1 = (0, 0, self.nx, self.ny) if box is None else box
        reach = 0.5 * self.h * math.sqrt(2)
        hard = np.zeros((i1 - i0, j1 - j0), dtype=bool)
        for box, d in wall_distance_boxes(self.bounds[0] + i0 * self.h, self.bounds[1] + j0 * self.h, self.h,
                                          hard.shape, walls, reach):
            hard[box] |= d <= reach
        return hard

    def free(self, hard):
        """Poses (headings x nx x ny bool) where the grown body covers no cell of ``hard``."""
        return np.stack([~ndimage.binary_dilation(hard, structure=fp[::-1, ::-1]) if hard.any()
                         else np.ones_like(hard) for fp in self.footprints])

    # ---- the field -----------------------------------------------------------------------------
    def compute(self, walls, goal, tolerance, window=None, edge=None):
        """Give the field ``(values, (x0, y0), step)``: values (2, headings, nx, ny), m, to the goal.

        Index 0 of the first axis is the car driving forward, 1 in reverse (a change costs ``cusp``);
        poses that cannot reach the goal, and poses not free, are ``inf``. ``window`` (i0, j0, i1, j1)
        restricts the lattice to those cells; ``edge`` (nx x ny, m) then values the poses on the
        window's border (an exit there costs the (x, y) cost-to-go of its cell), as if the goal
        were all round it.
        """
        i0, j0, i1, j1 = (0, 0, self.nx, self.ny) if window is None else window
        wx, wy = i1 - i0, j1 - j0
        r = self.footprints[0].shape[0] // 2  # walls this far outside the window still block poses in it
        box = (max(0, i0 - r), max(0, j0 - r), min(self.nx, i1 + r), min(self.ny, j1 + r))
        free = self.free(self.occupied(walls, box))[:, i0 - box[0]:i1 - box[0], j0 - box[1]:j1 - box[1]]
        n = 2 * self.k * wx * wy
        idx = np.arange(n).reshape(2, self.k, wx, wy)
        rows, cols, weights = [], [], []
        for q in range(self.k):
            for di, dj, dq, length in self.primitives[q]:
                e = (q + dq) % self.k
                a = (slice(max(0, -di), wx - max(0, di)), slice(max(0, -dj), wy - max(0, dj)))
                b = (slice(max(0, di), wx + min(0, di) or None), slice(max(0, dj), wy + min(0, dj) or None))
                ok = free[q][a] & free[e][b]
                # Dijkstra runs from the goal, so each edge is stored end pose -> start pose: driving
                # forward from (q, a) to (e, b), and in reverse the same arc back from (e, b) to (q, a)
                rows += [idx[0, e][b][ok], idx[1, q][a][ok]]
                cols += [idx[0, q][a][ok], idx[1, e][b][ok]]
                weights += [np.full(int(ok.sum()), length)] * 2
        both = free.ravel()
        rows += [idx[0].ravel()[both], idx[1].ravel()[both]]  # a stop: the other direction, for `cusp`
        cols += [idx[1].ravel()[both], idx[0].ravel()[both]]
        weights += [np.full(int(both.sum()), self.cusp)] * 2
        sources = self._goal_poses(goal, tolerance, (i0, j0, wx, wy), free)
        extra = []
        if edge is not None:
            border = np.zeros((wx, wy), dtype=bool)
            border[[0, -1], :] = border[:, [0, -1]] = True
            cells = border & np.isfinite(edge[i0:i1, j0:j1])
            for d in range(2):
                for q in range(self.k):
                    ok = cells & free[q]
                    extra.append((idx[d, q][ok], edge[i0:i1, j0:j1][ok]))
        # one virtual source: to the goal poses at cost 0, to the window's border at its (x, y) cost
        src = n
        for targets, cost in [(sources, np.zeros(len(sources)))] + extra:
            rows.append(np.full(len(targets), src))
            cols.append(targets)
            weights.append(np.asarray(cost, dtype=float) + 1e-9)  # a zero weight would be no edge
        graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(n + 1, n + 1)).tocsr()
        dist = dijkstra(graph, directed=True, indices=src)[:n]
        values = dist.reshape(2, self.k, wx, wy)
        values[:, ~free] = np.inf
        xmin, ymin = self.bounds[:2]
        return values, (xmin + i0 * self.h, ymin + j0 * self.h), self.h

    def window(self, walls, goal, tolerance, centre, half, edge):
        """Give the field over the square of half side ``half`` (m) round ``centre`` (x, y), its
        border valued by ``edge``, the (x, y) cost-to-go grid on the same cells (nx x ny, m)."""
        xmin, ymin = self.bounds[:2]
        ci, cj = int(round((centre[0] - xmin) / self.h)), int(round((centre[1] - ymin) / self.h))
        r = int(math.ceil(half / self.h))
        win = (max(0, ci - r), max(0, cj - r), min(self.nx, ci + r + 1), min(self.ny, cj + r + 1))
        return self.compute(walls, goal, tolerance, window=win, edge=edge)

    def _goal_poses(self, goal, tolerance, window, free):
        i0, j0, wx, wy = window
        xmin, ymin = self.bounds[:2]
        cx = xmin + self.h * (i0 + np.arange(wx))
        cy = ymin + self.h * (j0 + np.arange(wy))
        near = np.hypot(cx[:, None] - goal[0], cy[None, :] - goal[1]) <= tolerance
        ok = np.broadcast_to(near, free.shape) & free
        return np.nonzero(np.stack([ok, ok]).ravel())[0]

    def value(self, field, x, y, theta, reverse=False):
        """Give the field's value (m) at the lattice pose nearest (x, y, theta)."""
        values, (x0, y0), h = field
        q = int(round(theta / (2 * math.pi / self.k))) % self.k
        i, j = int(round((x - x0) / h)), int(round((y - y0) / h))
        if not (0 <= i < values.shape[2] and 0 <= j < values.shape[3]):
            return math.inf
        return float(values[int(reverse), q, i, j])
