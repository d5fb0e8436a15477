"""Maze files in hybridgen's own YAML form: wall segments (m) and optional bounds."""

import math
from dataclasses import dataclass
from os import PathLike

import numpy as np

from hybridgen.errors import ScenarioError
from hybridgen.inputs.reader import Reader
from hybridgen.inputs.source import read_source

__all__ = ["Maze", "load_maze", "read_bounds", "wall_array", "finite", "MAX_COORDINATE"]


@dataclass(frozen=True)
class Maze:
    """Wall segments (n x 4 array, m) and optional bounds (xmin, ymin, xmax, ymax)."""
    path: str
    walls: np.ndarray
    bounds: tuple | None
    description: str = ""


MAX_COORDINATE = 1e6  # m: differences and their squares stay far from overflowing a double


def finite(value):
    """Is ``value`` a finite number (False for an int too large for a double)?"""
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a double
        return False


def wall_array(src, raw, keys):
    """Validate a list of [x1, y1, x2, y2] rows into an n x 4 float array."""
    if not isinstance(raw, list):
        src.fail(keys, "expected a list of walls [x1, y1, x2, y2]")
    rows = []
    for i, row in enumerate(raw):
        if (not isinstance(row, list) or len(row) != 4
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in row)):
            src.fail(keys + (i,), "expected a wall [x1, y1, x2, y2] of four numbers (m)")
        if not all(finite(v) and abs(v) <= MAX_COORDINATE for v in row):
            src.fail(keys + (i,), f"wall coordinates must be finite, at most {MAX_COORDINATE:g} m in size")
        if row[0] == row[2] and row[1] == row[3]:
            src.fail(keys + (i,), "wall has zero length")
        rows.append([float(v) for v in row])
    return np.array(rows, dtype=float).reshape(-1, 4)


def read_bounds(src, bounds):
    """Validate ``bounds: [xmin, ymin, xmax, ymax]`` (m) of a maze file into a tuple, or None."""
    if bounds is None:
        return None
    if (not isinstance(bounds, list) or len(bounds) != 4
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and finite(v) for v in bounds)):
        src.fail(("bounds",), "expected [xmin, ymin, xmax, ymax] (m), four finite numbers")
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        src.fail(("bounds",), "expected xmin < xmax and ymin < ymax")
    return tuple(float(v) for v in bounds)


def load_maze(path: str | PathLike[str]) -> Maze:
    """Read a maze file: ``walls: [[x1, y1, x2, y2], ...]`` (m) and optional ``bounds``."""
    src = read_source(path, ScenarioError)
    r = Reader(src)
    if not isinstance(src.data, dict):
        r.fail((), "expected a mapping with 'walls'")
    data = r.mapping(src.data, (), ("walls", "bounds", "description"), required=("walls",))
    walls = wall_array(src, data["walls"], ("walls",))
    if len(walls) == 0:
        src.fail(("walls",), "a maze needs at least one wall")
    bounds = read_bounds(src, data.get("bounds"))
    description = data.get("description")
    if description is not None and not isinstance(description, str):
        src.fail(("description",), "expected a string")
    return Maze(str(path), walls, bounds, description or "")
