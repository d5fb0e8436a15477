"""The compiled cost-to-go fields (``templates/fields/hg_fields.c``), called with NumPy arrays.

Two shortest-path computations of an exploring run, both Dijkstra in C: the (x, y) distance over
a grid for :class:`~hybridgen.world.explore.Explorer` and the distance over the heading lattice of
:class:`~hybridgen.world.heading.HeadingField`. The module is built on first use and cached.
"""

import functools

import numpy as np

__all__ = ["FIT_FREE", "FIT_NONE", "FIT_TIGHT", "Lattice", "grid_field"]


@functools.lru_cache(maxsize=1)
def _module():
    from hybridgen.compiler.build import build_fields

    return build_fields()


def _scratch(ffi, n):
    """The Dijkstra's scratch of n nodes: heap and slot (ints), key (doubles), as C views."""
    return [ffi.from_buffer(t, np.empty(n, dtype=d)) for t, d in (("int[]", np.intc), ("int[]", np.intc),
                                                                 ("double[]", float))]


def grid_field(hard, penalty, source, step):
    """Give the 8-neighbour shortest-path lengths (m, ``inf`` where unreached) over an nx x ny grid
    of cells ``step`` m apart from the flat cell index ``source``: a step a -> b costs its length
    times the mean of ``penalty`` at a and b; cells ``hard`` are impassable, and so is a diagonal
    step past one."""
    mod = _module()
    hard = np.ascontiguousarray(hard, dtype=np.uint8)
    penalty = np.ascontiguousarray(penalty, dtype=float)
    if hard.ndim != 2:
        raise ValueError(f"hard must be an nx x ny grid, not of shape {hard.shape}")
    nx, ny = hard.shape
    if penalty.shape != hard.shape:
        raise ValueError(f"penalty has shape {penalty.shape}, the grid {hard.shape}")
    dist = np.empty((nx, ny))
    ffi, lib = mod.ffi, mod.lib
    lib.hg_grid_field(nx, ny, float(step), ffi.from_buffer("unsigned char[]", hard),
                      ffi.from_buffer("double[]", penalty), int(source), ffi.from_buffer("double[]", dist),
                      *_scratch(ffi, nx * ny))
    return dist


FIT_NONE, FIT_TIGHT, FIT_FREE = 0, 1, 2  # how the body fits at a pose: hg_fields.h's HG_FIT_*


class Lattice:
    """The heading lattice's moves, ready for the C: ``moves`` (k x m x 4) per heading bin the forward
    primitives (di, dj, dq, length m), dq in {-1, 0, 1}; ``cusp`` (m) a change of direction; a move
    into or out of a tight pose costs ``squeeze`` times its length (0: none)."""

    def __init__(self, moves, cusp, squeeze=0.0):
        mod = _module()
        self.ffi, self.lib = mod.ffi, mod.lib
        moves = np.asarray(moves, dtype=float)
        if moves.ndim != 3 or moves.shape[2] != 4:
            raise ValueError(f"moves must be k x m x 4 (di, dj, dq, length), not {moves.shape}")
        if not np.isin(moves[:, :, 2], (-1, 0, 1)).all():
            raise ValueError("a move turns by -1, 0 or 1 heading bins")
        if not (np.equal(moves[:, :, :2], np.round(moves[:, :, :2])).all() and (moves[:, :, 3] >= 0).all()):
            raise ValueError("a move goes a whole number of cells, for a length >= 0")
        if not (cusp >= 0 and squeeze >= 0):
            raise ValueError(f"cusp and squeeze must be >= 0, got {cusp} and {squeeze}")
        self.k = moves.shape[0]
        self._arrays = [np.ascontiguousarray(moves[:, :, c].ravel(), dtype=np.intc) for c in range(3)]
        self._arrays.append(np.ascontiguousarray(moves[:, :, 3].ravel()))
        self._c = self.ffi.new("hg_lattice *", {"k": self.k, "moves": moves.shape[1], "cusp": float(cusp),
                                                     "squeeze": float(squeeze)})
        self._views = [self.ffi.from_buffer(t, a) for t, a in zip(("int[]",) * 3 + ("double[]",), self._arrays)]
        self._c.move_di, self._c.move_dj, self._c.move_dq, self._c.move_len = self._views

    def field(self, fit, seeds):
        """Give the field (2 x k x wx x wy, m; ``inf`` where unreached) of the poses ``fit`` (k x wx x
        wy: FIT_NONE, FIT_TIGHT or FIT_FREE, how the body fits; a bool array counts True as free),
        ending where ``seeds`` (2 x k x wx x wy, m) is finite at that cost (0 at the goal, the (x, y)
        cost-to-go on a window's border); seeds where the body does not fit are not taken."""
        fit = np.asarray(fit)
        fit = np.ascontiguousarray(np.where(fit, FIT_FREE, FIT_NONE) if fit.dtype == bool else fit, dtype=np.uint8)
        if fit.ndim != 3 or fit.shape[0] != self.k:
            raise ValueError(f"fit must be {self.k} x wx x wy, not {fit.shape}")
        if fit.max(initial=0) > FIT_FREE:
            raise ValueError(f"fit must hold FIT_NONE (0), FIT_TIGHT (1) or FIT_FREE (2), not {fit.max()}")
        dist = np.array(seeds, dtype=float, order="C")
        if dist.shape != (2,) + fit.shape:
            raise ValueError(f"seeds must be {(2,) + fit.shape}, not {dist.shape}")
        self._c.wx, self._c.wy = fit.shape[1:]
        self.lib.hg_lattice_field(self._c, self.ffi.from_buffer("unsigned char[]", fit),
                                  self.ffi.from_buffer("double[]", dist), *_scratch(self.ffi, dist.size))
        return dist
