"""The compiled trace search chooses the same trace as the plain-Python reference search."""

import numpy as np
import pytest

from hybridgen.reference.search import reference_search
from hybridgen.world.maze import load_maze

from conftest import ROOT

MAZE = ROOT / "examples" / "mazes" / "paper.yaml"


def _free_states(k, env, rng, n, extra):
    out = []
    while len(out) < n:
        x = np.array([rng.uniform(0.5, 7.5), rng.uniform(0.5, 3.5), rng.uniform(-np.pi, np.pi)] + extra(rng))
        if k.margins(k.model.modes[0].name, x, env)[0] > 0.05:
            out.append(x)
    return out


@pytest.mark.parametrize("name, extra", [
    ("tracked_car", lambda rng: []),
    ("wheeled_car", lambda rng: [rng.uniform(-3, 3)]),
])
def test_compiled_search_chooses_the_reference_trace(kernels, name, extra):
    k = kernels(name)
    env = k.environment(load_maze(MAZE).walls, safety=0.05)
    rng = np.random.default_rng(7)
    states = _free_states(k, env, rng, 12, extra)
    modes = [m.name for m in k.model.modes]
    for i, x in enumerate(states):
        mode = modes[i % len(modes)]
        fast = k.search(mode, x, env, horizon=1.0, t_min=0.1, t_max=0.4)
        slow = reference_search(k.model, k, mode, x, env, horizon=1.0, t_min=0.1, t_max=0.4)
        assert (fast is None) == (slow is None)
        if fast is None:
            continue
        assert fast.cost <= slow.cost + 1e-9
        if abs(fast.cost - slow.cost) < 1e-12:
            assert fast.modes == slow.modes
            np.testing.assert_allclose(fast.dwells, slow.dwells, atol=1e-9)
        assert fast.explored <= slow.explored  # the bound only removes work


def test_unbounded_compiled_search_explores_every_trace_like_the_reference(kernels):
    k = kernels("tracked_car")
    env = k.environment(load_maze(MAZE).walls)
    x = np.array([3.0, 1.0, 0.5])
    fast = k.search("forward_straight", x, env, horizon=1.0, t_min=0.1, t_max=0.4, bound=False)
    slow = reference_search(k.model, k, "forward_straight", x, env, horizon=1.0, t_min=0.1, t_max=0.4)
    assert fast.explored == slow.explored and fast.blocked == slow.blocked
    assert fast.modes == slow.modes and fast.cost == pytest.approx(slow.cost, abs=1e-12)


def test_blocked_everywhere_gives_no_trace(kernels):
    k = kernels("tracked_car")
    # a box 0.2 m around the car: every mode that moves hits a wall before t_min, and stop
    # is blocked too because the body already crosses the walls.
    walls = np.array([[-0.1, -0.1, 0.4, -0.1], [0.4, -0.1, 0.4, 0.1], [0.4, 0.1, -0.1, 0.1]])
    assert k.search("stop", np.array([0.0, 0.0, 0.0]), walls, horizon=1.0, t_min=0.1, t_max=0.4) is None


def test_forced_transition_is_the_only_successor(kernels):
    k = kernels("wheeled_car")
    x = np.array([0.0, 0.0, 0.0, 2.95])  # 0.01 s of steering left reaches u = 3
    trace = k.search("steer_left_fwd", x, np.zeros((0, 4)), horizon=1.0, t_min=0.1, t_max=0.4,
                     forced="hold_fwd")
    assert trace.modes[0] == "hold_fwd"
    trace = k.search("hold_fwd", x, np.zeros((0, 4)), horizon=1.0, t_min=0.1, t_max=0.4)
    # steering left from u = 2.95 for at least t_min would pass u = 3: that branch is blocked
    assert "steer_left_fwd" != trace.modes[0] or trace.dwells[0] >= 0.1
