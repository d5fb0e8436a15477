"""The heading-aware cost-to-go (hybridgen/world/heading.py): on open ground it is the Reeds-Shepp
distance (OMPL's, an independent reference) up to the lattice's discretisation, and in a corridor
too narrow to turn in it charges a car facing the wrong way for backing out, where the (x, y)
cost-to-go is the same at both headings. The Explorer's window of it follows the car and the walls
it sees; a scenario asks for it only with a cost that reads the heading."""

import math

import numpy as np
import pytest

from hybridgen.cli import main
from hybridgen.errors import ScenarioError
from hybridgen.model.system import load_model
from hybridgen.simulate.scenario import load_scenario
from hybridgen.world.explore import Explorer
from hybridgen.world.heading import HeadingField

from conftest import ROOT, model_path


@pytest.fixture(scope="module")
def body():
    return load_model(model_path("tracked_car")).body


def test_on_open_ground_the_field_is_the_reeds_shepp_distance(body):
    ob = pytest.importorskip("ompl.base")
    field = HeadingField((0, 0, 6, 6), body, 0.5, cusp=0.0)
    values = field.compute((3.0, 3.0), 0.05)
    space = ob.ReedsSheppStateSpace(0.5)
    a, g = space.allocState(), space.allocState()
    g.setX(3.0)
    g.setY(3.0)
    rng = np.random.default_rng(7)
    ratios = []
    for _ in range(30):
        x, y = (round(v, 1) for v in rng.uniform(1.5, 4.5, size=2))
        theta = 2 * math.pi * int(rng.integers(16)) / 16
        a.setX(x)
        a.setY(y)
        a.setYaw((theta + math.pi) % (2 * math.pi) - math.pi)
        best = math.inf
        for k in range(72):  # the goal has no heading: the shortest over all
            g.setYaw(2 * math.pi * k / 72 - math.pi)
            best = min(best, space.distance(a, g))
        got = min(field.value(values, x, y, theta), field.value(values, x, y, theta, reverse=True))
        if best > 0.3:
            ratios.append(got / best)
    assert min(ratios) >= 0.97  # never shorter than the shortest path (rounding aside)
    assert np.median(ratios) <= 1.15  # and close to it: 16 headings, 0.1 m cells


def test_in_a_corridor_too_narrow_to_turn_facing_away_costs_a_reverse(body):
    # 0.78 m wide, closed at x = 6, open into a room at x < 1: the goal is in the room
    walls = np.array([[1, 0, 6, 0], [1, 0.78, 6, 0.78], [6, 0, 6, 0.78],
                      [0, -2, 0, 3], [0, -2, 1, -2], [0, 3, 1, 3], [1, -2, 1, 0], [1, 0.78, 1, 3]])
    bounds, goal = (-0.5, -2.5, 6.5, 3.5), (0.5, 0.39)
    cusp = 0.5
    field = HeadingField(bounds, body, 0.5, cusp=cusp)
    field.add_walls(walls)
    values = field.compute(goal, 0.3)
    x, y = 4.0, 0.39
    facing_goal = field.value(values, x, y, math.pi)
    facing_away = field.value(values, x, y, 0.0)  # driving forward now: stop, then back out
    backing = field.value(values, x, y, 0.0, reverse=True)  # already reversing
    straight = x - goal[0]  # straight out to the goal (within the tolerance, the rest counts straight on)
    assert facing_goal == pytest.approx(straight, abs=0.25)
    assert backing == pytest.approx(straight, abs=0.25)
    assert facing_away == pytest.approx(backing + cusp, abs=1e-6)
    assert facing_away - facing_goal > 0.4  # the (x, y) cost-to-go has one value for both


def test_a_window_round_the_goal_gives_the_full_fields_values_near_it(body):
    walls = np.array([[0, 0, 8, 0], [8, 0, 8, 8], [8, 8, 0, 8], [0, 8, 0, 0], [4, 0, 4, 6]])
    bounds, goal = (0, 0, 8, 8), (6.0, 1.5)
    edge = Explorer(walls, bounds, goal, body, sense_range=None, clearance=0.1).field()[0]
    field = HeadingField(bounds, body, 0.5)
    field.add_walls(walls)
    window = field.window(goal, 0.3, (6.0, 2.0), 1.5, edge)
    full = field.compute(goal, 0.3)
    values, (x0, y0), h = window
    assert values.shape[2:] == (31, 31) and (x0, y0) == pytest.approx((4.5, 0.5))
    # 0.5 m from the goal the shortest way stays well inside the window: the border does not matter
    for q in range(16):
        for reverse in (False, True):
            got = field.value(window, 6.0, 2.0, q * math.pi / 8, reverse)
            assert got == pytest.approx(field.value(full, 6.0, 2.0, q * math.pi / 8, reverse), abs=1e-9)
    # on the far side of the wall the window's border is what leads out: a finite value all the same
    far = field.window(goal, 0.3, (2.0, 1.0), 1.0, edge)
    assert any(np.isfinite(field.value(far, 2.0, 1.0, q * math.pi / 8)) for q in range(16))


def test_the_explorer_gives_a_window_that_follows_the_car_and_new_walls(body):
    walls = np.array([[0, 0, 10, 0], [10, 0, 10, 4], [10, 4, 0, 4], [0, 4, 0, 0], [7, 0, 7, 3]])
    explorer = Explorer(walls, (0, 0, 10, 4), (8.0, 1.0), body, sense_range=2.5,
                        heading={"radius": 0.5, "window": 4.0, "cusp": 0.5, "inflate": 0.05, "tolerance": 0.3})
    explorer.sense((2.0, 1.0, 0.0))
    values, (x0, y0), h = explorer.heading_field(2.0, 1.0)
    assert values.shape == (16, 41, 31) and values.flags.c_contiguous  # x 0-4 m, y 0-3 m and np.isfinite(values).all()
    assert (x0, y0) == pytest.approx((0.0, 0.0))  # the window is clipped to the maze
    assert not explorer.window_stale(2.5, 1.0) and explorer.window_stale(3.1, 1.0)
    assert explorer.heading_field(2.5, 1.0)[0] is values  # no new walls, near the centre: the same
    # at (2, 0.3) the body facing south crosses the wall y = 0: that pose takes the cell's best + cusp
    i, j = round((2.0 - x0) / h), round((0.3 - y0) / h)
    assert values[12, i, j] == pytest.approx(values[[0, 8], i, j].min() + 0.5)
    assert explorer.sense((5.0, 1.0, 0.0))  # the wall at x = 7 comes into view
    assert explorer.window_stale(2.0, 1.0)


def test_a_heading_aware_field_needs_a_cost_that_reads_the_heading(tmp_path, capsys):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"model: {model_path('tracked_car')}\nmaze: {ROOT / 'examples/mazes/blind_alley.yaml'}\n"
                        "start: {x: 3.0, y: 0.39, theta: 0.0}\ngoal: {x: 10.5, y: 2.5}\n"
                        "sensing: {range: 2.5}\nexplore:\n  heading: {radius: 0.5}\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(scenario)
    assert exc.value.key == "explore.heading" and exc.value.line == 7
    assert "does not read cost_to_go(x, y, theta)" in str(exc.value)
    assert main(["run", str(scenario), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "explore.heading" in err[0]


@pytest.fixture(scope="module")
def heading_kernels(tmp_path_factory):
    """The tracked car's heading-aware variant (bench/tight.py's): compiled kernels and the model."""
    from bench.tight import heading_model
    from hybridgen.kernels.compiled import compile_model

    path = heading_model("tracked_car", tmp_path_factory.mktemp("heading_model"))
    return compile_model(path), load_model(path)


def test_the_compiled_cost_reads_the_heading_layers_as_the_reference_does(heading_kernels):
    from hybridgen.reference.predictors import LambdifyPredictor
    from hybridgen.solve.cascade import solve_model

    k, model = heading_kernels
    rng = np.random.default_rng(21)
    values = rng.uniform(0.0, 10.0, (16, 17, 9))  # 16 headings over an 8 m x 4 m box
    field = (values, (0.0, 0.0), 0.5)
    params = {"w_goal": 0.0, "w_path": 1.0}
    env = k.environment(np.zeros((0, 4)), params, field=field)
    reference = LambdifyPredictor(model, solve_model(model), np.zeros((0, 4)), params, field=field)
    flat = k.environment(np.zeros((0, 4)), params, field=(values[0], (0.0, 0.0), 0.5))
    differs = 0
    for i in range(30):
        mode = model.modes[i % len(model.modes)].name
        x0 = np.array([rng.uniform(-0.5, 8.5), rng.uniform(-0.5, 4.5), rng.uniform(-2 * math.pi, 2 * math.pi)])
        t = rng.uniform(0.0, 1.0)
        expected = reference.segment_cost(mode, x0, t)
        got = k.segment_cost(mode, x0, t, env)
        assert abs(got - expected) <= 1e-8 * max(abs(expected), 1e-300), (mode, x0, t, got, expected)
        differs += abs(k.segment_cost(mode, x0, t, flat) - got) > 1e-6
    assert differs >= 25  # the heading layers are read: one layer alone gives other costs


def test_a_field_of_one_layer_ignores_the_heading(heading_kernels):
    k, model = heading_kernels
    values = np.random.default_rng(22).uniform(0.0, 10.0, (17, 9))
    params = {"w_goal": 0.0, "w_path": 1.0}
    plain = k.environment(np.zeros((0, 4)), params, field=(values, (0.0, 0.0), 0.5))
    layered = k.environment(np.zeros((0, 4)), params, field=(values[None].repeat(16, axis=0), (0.0, 0.0), 0.5))
    x0 = np.array([3.0, 2.0, 0.7])
    for mode in model.modes:
        a, b = k.segment_cost(mode.name, x0, 0.6, plain), k.segment_cost(mode.name, x0, 0.6, layered)
        assert a == pytest.approx(b, rel=1e-12)


def test_the_heading_aware_cost_takes_the_tracked_car_into_a_bay_without_touching_a_wall(tmp_path):
    """alcove_4: a bay 0.98 m wide off a 1.11 m corridor, where the (x, y) cost-to-go leaves the
    tracked car stopped nose first against the bay's corner (bench/tight.md); the heading-aware
    one lines the car up before the bay. Collisions by Shapely against the true walls."""
    from bench.fullmap import Footprint, path_clear
    from bench.tight import scenario_file
    from hybridgen.kernels.compiled import compile_model
    from hybridgen.simulate.run import run_scenario
    from hybridgen.world.families import generate

    case = generate("alcove", 4)
    sc = load_scenario(scenario_file(case, "tracked_car", tmp_path, 20.0, "heading"))
    record = run_scenario(sc, compile_model(sc.model.path))
    poses = np.array([s.state[:3] for s in record.samples])
    assert record.reached and math.dist(poses[-1, :2], case.goal) <= case.tolerance
    assert path_clear(Footprint(case.walls, sc.model.body), poses)
