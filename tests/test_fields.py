"""The compiled cost-to-go fields (hybridgen/kernels/fields.py over templates/fields/hg_fields.c)
against SciPy's Dijkstra on explicitly built graphs (tests/hg_reference.py), and the heading
lattice's incremental bookkeeping of free poses against a dilation of all walls at once."""

import numpy as np
import pytest
from scipy import ndimage

from hybridgen.kernels.fields import FIT_FREE, FIT_NONE, FIT_TIGHT, Lattice, grid_field
from hybridgen.model.system import load_model
from hybridgen.world.heading import HeadingField

from conftest import model_path
from hg_reference import grid_field_scipy, lattice_field_scipy


def _same(got, want):
    assert (np.isfinite(got) == np.isfinite(want)).all()
    fin = np.isfinite(want)
    assert np.abs(got[fin] - want[fin]).max(initial=0.0) <= 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_the_grid_field_is_scipys_dijkstra(seed):
    rng = np.random.default_rng(seed)
    nx, ny = rng.integers(2, 70, 2)
    hard = rng.random((nx, ny)) < 0.2
    penalty = np.where(rng.random((nx, ny)) < 0.3, 5.0, 1.0)
    source = int(rng.choice(np.nonzero(~hard.ravel())[0]))
    got = grid_field(hard, penalty, source, 0.1)
    _same(got, grid_field_scipy(hard, penalty, source, 0.1))
    assert np.isfinite(got).sum() > 1


def _moves(rng, k):
    """Random primitives: per heading one move each turning right, left and straight."""
    return np.array([[(rng.integers(-3, 4), rng.integers(-3, 4), dq, rng.uniform(0.1, 0.5)) for dq in (-1, 1, 0)]
                     for _ in range(k)], dtype=float)


@pytest.mark.parametrize("seed", range(8))
def test_the_lattice_field_is_scipys_dijkstra(seed):
    rng = np.random.default_rng(100 + seed)
    k = (1, 2)[seed] if seed < 2 else int(rng.integers(3, 17))  # one and two bins fold the turns together
    wx, wy = int(rng.integers(1, 35)), int(rng.integers(1, 35))
    fit = rng.choice(np.array([FIT_NONE, FIT_TIGHT, FIT_FREE], dtype=np.uint8), size=(k, wx, wy), p=[0.1, 0.2, 0.7])
    seeds = np.where(rng.random((2, k, wx, wy)) < 0.01, rng.uniform(0.0, 3.0, (2, k, wx, wy)), np.inf)
    moves, cusp, squeeze = _moves(rng, k), (0.0 if seed % 3 == 0 else 0.5), (0.0 if seed % 2 else 2.0)
    got = Lattice(moves, cusp, squeeze).field(fit, seeds)
    _same(got, lattice_field_scipy(fit, moves, cusp, seeds, squeeze))
    reached_tight = np.isfinite(got) & np.broadcast_to(fit == FIT_TIGHT, got.shape) & ~np.isfinite(seeds)
    assert reached_tight.any() == (squeeze > 0)  # tight poses are reached only through squeezed moves
    assert not np.isfinite(got[np.broadcast_to(fit == FIT_NONE, got.shape)]).any()


def test_a_tight_pose_costs_squeeze_times_more_to_pass_and_a_pose_the_body_does_not_fit_stops_a_path():
    # a line of cells, one heading, one move a cell to the right, the goal at the right end
    moves = np.array([[[1, 0, 0, 0.1]]])
    seeds = np.full((2, 1, 5, 1), np.inf)
    seeds[:, 0, 4, 0] = 0.0
    fit = np.array([[[FIT_FREE], [FIT_FREE], [FIT_TIGHT], [FIT_FREE], [FIT_FREE]]], dtype=np.uint8)  # 1 x 5 x 1
    got = Lattice(moves, 0.5, squeeze=3.0).field(fit, seeds)
    assert got[0, 0, :, 0] == pytest.approx([0.8, 0.7, 0.4, 0.1, 0.0])  # into and out of the tight cell: 3 x
    # reversing there: back out into the free cell (3 x 0.1), stop (0.5) and on (0.7), cheaper than a
    # stop in the tight cell (3 x 0.5) and on from it (0.4)
    assert got[1, 0, 2, 0] == pytest.approx(0.3 + 0.5 + 0.7)
    fit[0, 2, 0] = FIT_NONE
    got = Lattice(moves, 0.5, squeeze=3.0).field(fit, seeds)
    assert not np.isfinite(got[:, 0, :3, 0]).any() and got[0, 0, 3, 0] == pytest.approx(0.1)


def test_walls_taken_in_one_by_one_free_the_poses_a_whole_dilation_does():
    body = load_model(model_path("wheeled_car")).body
    rng = np.random.default_rng(5)
    walls = np.c_[rng.uniform(0, 6, (12, 2)), rng.uniform(0, 6, (12, 2))]
    one_by_one = HeadingField((0, 0, 6, 6), body, 0.8)
    for w in walls:
        one_by_one.add_walls(w[None])
    at_once = HeadingField((0, 0, 6, 6), body, 0.8)
    at_once.add_walls(walls)
    assert (one_by_one.hard == at_once.hard).all() and 0 < at_once.hard.sum() < at_once.hard.size
    assert (one_by_one.fit == at_once.fit).all()
    for q, fp in enumerate(at_once.footprints):
        want = ~ndimage.binary_dilation(at_once.hard, structure=fp[::-1, ::-1])
        assert (one_by_one.free[q] == want).all()
        # the body shrunk by a cell (the footprint with grow = -h) covers a wall cell: no fit
        small = at_once._footprint(2 * np.pi * q / at_once.k, -at_once.h, fp.shape[0])
        none = ndimage.binary_dilation(at_once.hard, structure=small[::-1, ::-1])
        assert ((at_once.fit[q] == FIT_NONE) == none).all() and none.any() and (none < ~want).any()


def test_a_body_narrower_than_two_cells_still_does_not_fit_across_a_wall():
    body = load_model(model_path("wheeled_car")).body  # 0.4 m wide: shrunk by a 0.25 m cell, nothing is left
    field = HeadingField((0, 0, 4, 4), body, 0.8, resolution=0.25)
    field.add_walls(np.array([[2.0, 0.0, 2.0, 4.0]]))
    i, j = 8, 8  # the cell at (2, 2), on the wall
    assert (field.fit[:, i, j] == FIT_NONE).all() and (field.fit[:, 1, 8] == FIT_FREE).all()
