"""Exploration without a map: every maze of examples/sweeps/micromouse.yaml reached by both cars at
two horizons, run as a sweep on a Dask LocalCluster with two workers, each trajectory checked for
collisions by Shapely (not the kernels) against the true walls, most of which the car never knew.
"""

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from hybridgen.cli import main
from hybridgen.simulate.run import run_scenario
from hybridgen.simulate.scenario import load_scenario
from hybridgen.sweep import COLUMNS, apply_overrides, load_sweep
from hybridgen.world.explore import Explorer

from conftest import MM_DIR, ROOT
from hg_reference import trajectory_clearance

SWEEP = ROOT / "examples" / "sweeps" / "micromouse.yaml"
SCENARIOS = ROOT / "examples" / "scenarios"
TRAPS = ["serpentine", "dead_end_goal", "u_trap"]


def _needs(path):
    """The sweep's scenarios that need ../shared (the micromouse files) run only where it is."""
    return Path(path).parent.name == "micromouse" and not MM_DIR.is_dir()


ABSENT = "../shared/mazes/micromouse not present"
PARAMS = [pytest.param(Path(p).stem, marks=pytest.mark.skipif(_needs(p), reason=ABSENT))
          for p in load_sweep(SWEEP).scenarios]


@pytest.fixture(scope="module")
def sweep_out(tmp_path_factory, hybridgen_cache):
    """The exploration sweep, ``hybridgen sweep --scheduler ADDRESS`` on a two-worker LocalCluster."""
    distributed = pytest.importorskip("dask.distributed")
    sweep = load_sweep(SWEEP)
    scenarios = [p for p in sweep.scenarios if not _needs(p)]
    tmp = tmp_path_factory.mktemp("explore_sweep")
    (tmp / "sweep.yaml").write_text(yaml.safe_dump({"scenarios": scenarios, "grid": sweep.grid, "save_runs": True}))
    out = tmp / "out"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        status = main(["sweep", str(tmp / "sweep.yaml"), "--out", str(out), "--quiet",
                       "--scheduler", cluster.scheduler_address])
    assert status == 0
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return dataclasses.replace(sweep, scenarios=tuple(scenarios)), out, rows


def test_sweep_writes_one_row_per_run_and_the_figure(sweep_out):
    sweep, out, rows = sweep_out
    assert len(rows) == len(sweep.runs) == 2 * len(sweep.scenarios)
    with open(out / "results.csv", newline="") as fh:
        assert csv.DictReader(fh).fieldnames == COLUMNS
    assert {json.loads(r["parameters"])["controller.horizon"] for r in rows} == {1.0, 1.5}
    assert (out / "summary.png").stat().st_size > 10_000
    assert (out / "summary.md").read_text().count("\n") == 2 + len(rows)


@pytest.mark.parametrize("name", PARAMS)
def test_exploration_reaches_the_goal_without_touching_a_wall(sweep_out, name):
    sweep, out, rows = sweep_out
    path = next(p for p in sweep.scenarios if Path(p).stem == name)
    mine = [r for r in rows if r["scenario"] == name]
    assert len(mine) == 2
    for row in mine:
        label = f"{name} {row['parameters']}"
        assert row["reached"] == "True", f"{label}: did not reach the goal"
        assert row["collision"] == "False" and int(row["blocked_stops"]) == 0, label
        scenario = apply_overrides(load_scenario(path), json.loads(row["parameters"]))
        clearance = trajectory_clearance(scenario.model, scenario.maze.walls,
                                         out / "runs" / row["run_id"] / "trajectory.csv")
        assert clearance > 0.0, f"{label}: the body touches a wall"
        assert float(row["min_clearance"]) == pytest.approx(min(clearance, 2.0), abs=1e-9), label
        seen = json.loads((out / "runs" / row["run_id"] / "summary.json").read_text())["walls_seen"]
        assert seen, f"{label}: no wall was ever sensed"
        if not name.startswith("explore_"):  # a first run through a competition maze sees only part of it
            assert len(seen) < len(scenario.maze.walls), f"{label}: every wall was seen"


@pytest.mark.parametrize("maze", TRAPS)
def test_the_paper_cost_is_trapped_where_exploration_is_not(tmp_path, kernels, maze):
    """The trap mazes do trap a greedy controller: with the paper's cost the tracked car never arrives."""
    scenario = load_scenario(SCENARIOS / f"explore_{maze}_tracked.yaml")
    greedy = apply_overrides(scenario, {"parameters.w_goal": 1, "parameters.w_path": 0, "limits.time": 60})
    record = run_scenario(greedy, kernels("tracked_car"), out_dir=tmp_path)
    summary = record.summary()
    assert summary["reached"] is False and summary["collision"] is False
    assert trajectory_clearance(scenario.model, scenario.maze.walls, tmp_path / "trajectory.csv") > 0


def _backed_up(samples, reverse):
    """Metres driven in modes whose name contains ``reverse``; asserts each reverse follows a stop."""
    backed = 0.0
    for a, b in zip(samples, samples[1:]):
        if reverse in a["mode"]:
            backed += math.hypot(float(b["x [m]"]) - float(a["x [m]"]), float(b["y [m]"]) - float(a["y [m]"]))
        if reverse in b["mode"] and reverse not in a["mode"]:
            assert "stop" in a["mode"], f"{a['mode']} -> {b['mode']} without a stop"
    return backed


REVERSING = [pytest.param("explore_blind_alley_wheeled", "_rev"),
             pytest.param("explore_blind_alley_tracked", "reverse_"),
             pytest.param("aamc15_wheeled", "_rev", marks=pytest.mark.skipif(not MM_DIR.is_dir(), reason=ABSENT))]


@pytest.mark.parametrize("name, reverse", REVERSING)
def test_backs_out_of_dead_ends_after_a_stop(sweep_out, name, reverse):
    """Where there is no room to turn, the car stops and reverses out (>= 2 m at each horizon)."""
    sweep, out, rows = sweep_out
    for row in (r for r in rows if r["scenario"] == name):
        with open(out / "runs" / row["run_id"] / "trajectory.csv", newline="") as fh:
            samples = list(csv.DictReader(fh))
        assert _backed_up(samples, reverse) >= 2.0, f"{name} {row['parameters']}"
        if "blind_alley" in name:  # it went deep enough into the alley to need reversing
            assert max(float(s["x [m]"]) for s in samples if float(s["y [m]"]) < 0.78) > 5.0


def test_the_explorer_sees_only_walls_in_range_and_line_of_sight(models):
    """A wall behind another is hidden; one beyond the range is not seen; one in view is."""
    walls = [[2, -1, 2, 1],      # in view, 1.5 m ahead
             [3, -0.5, 3, 0.5],  # hidden behind the first
             [0, 5, 1, 5],       # 5 m away: out of range
             [-1, 1, 1, 1]]      # beside the car
    explorer = Explorer(walls, (-2, -2, 6, 6), (5, 0), models("tracked_car").body, sense_range=2.5)
    assert explorer.sense((0.0, 0.0, 0.0))
    assert explorer.seen.tolist() == [True, False, False, True]
    assert not explorer.sense((0.0, 0.0, 0.0))  # nothing new
    field, origin, step = explorer.field()
    assert explorer.distance(5, 0) == pytest.approx(0.0, abs=step)
    # unknown space counts as open: the way round the known wall, not through it
    assert explorer.distance(0, 0) > 5.0



# Sight lines that touch an occluder (issue 15). The eye is a point (a body of zero size at the
# origin) and the target wall (2, -1)-(2, 1) is sampled at six points; each sight line k, from
# the eye to sample k, passes through X_k = sample_k / 2 exactly (halving is exact). Shapely
# decides what each sight line meets.
TARGET = [2.0, -1.0, 2.0, 1.0]
SAMPLES = 6


def _sight_points():
    ts = np.linspace(0.0, 1.0, SAMPLES)
    return np.c_[TARGET[0] + ts * (TARGET[2] - TARGET[0]), TARGET[1] + ts * (TARGET[3] - TARGET[1])]


def _occluders(kind, shift):
    """One occluder per sight line, touching it (shift 0) or ``shift`` m off it."""
    walls = []
    for pt in _sight_points():
        x, y = pt / 2 + [0.0, shift]
        if kind == "wall end":      # a wall ending on the sight line, off to one side
            walls.append([x, y, x - 0.05, y])
        elif kind == "post":        # two walls meeting at a post on the sight line
            walls += [[x, y, x - 0.05, y], [x, y, x, y + 0.05]]
        elif kind == "point":       # a wall of zero length on the sight line
            walls.append([x, y, x, y])
        else:                       # "along": a wall lying on the sight line
            walls.append([pt[0] / 4, pt[1] / 4 + shift, x, y])
    return walls


def _sees_target(walls):
    """Shapely's answer: is any sight line from the origin to a sample of the target clear?"""
    def geometry(w):  # a wall of zero length as a point: Shapely finds no line meeting a line of zero length
        return shapely.Point(w[:2]) if w[:2] == w[2:] else shapely.LineString([w[:2], w[2:]])

    others = shapely.GeometryCollection([geometry(list(w)) for w in walls])
    return any(not shapely.intersects(shapely.LineString([(0.0, 0.0), tuple(pt)]), others)
               for pt in _sight_points())


@pytest.mark.parametrize("kind", ["wall end", "post", "point", "along"])
@pytest.mark.parametrize("shift", [0.0, 1e-9])
def test_a_sight_line_that_touches_a_wall_is_blocked(models, kind, shift):
    """Touching blocks: through a wall's end, a post or a point wall, or along a wall, the target is
    hidden; 1e-9 m beside them it is seen."""
    eye = dataclasses.replace(models("tracked_car").body, length=0.0, width=0.0, rear_offset=0.0)
    occluders = _occluders(kind, shift)
    walls = [TARGET] + occluders
    explorer = Explorer(walls, (-1, -2, 3, 2), (2.5, 0), eye, sense_range=5.0, samples=SAMPLES)
    assert explorer.sense((0.0, 0.0, 0.0))
    assert bool(explorer.seen[0]) == _sees_target(occluders) == (shift > 0), (kind, shift)
    assert explorer.seen[1:].all()  # the occluders themselves are in plain view


@pytest.mark.skipif(not MM_DIR.is_dir(), reason=ABSENT)
@pytest.mark.parametrize("car", ["tracked", "wheeled"])
def test_at_one_metre_cells_the_car_drives_off_its_start(tmp_path, kernels, car):
    """Issue 15: at 1 m cells the car's front edge at the start lies on the line of the next cell's
    walls; it used to be taken for a collision (one blocked stop, min clearance -0.0)."""
    text = (SCENARIOS / "micromouse" / f"zigzag_{car}.yaml").read_text()
    for old, new in (("cell_size: 1.2", "cell_size: 1.0"), ("x: 0.6, y: 0.6", "x: 0.5, y: 0.5"),
                     ("goal: {x: 9, y: 9", "goal: {x: 7.5, y: 7.5"), ("time: 400", "time: 3"),
                     ("../../models/", f"{ROOT}/examples/models/"),
                     ("../../../../shared/mazes/micromouse/", f"{MM_DIR}/")):
        assert old in text, old
        text = text.replace(old, new)
    (tmp_path / "zigzag_1m.yaml").write_text(text)
    scenario = load_scenario(tmp_path / "zigzag_1m.yaml")
    record = run_scenario(scenario, kernels(f"{car}_car"), out_dir=tmp_path)
    summary = record.summary()
    start, end = record.samples[0][2], record.samples[-1][2]
    assert math.hypot(end[0] - start[0], end[1] - start[1]) > 0.5, (start, end)
    assert summary["blocked_stops"] == 0 and summary["collision"] is False
    assert summary["min_clearance"] > 0.0 and math.copysign(1.0, summary["min_clearance"]) > 0


def test_the_search_gets_only_the_walls_seen_so_far(monkeypatch, tmp_path, kernels):
    """The supervisor of an exploring run is handed the remembered walls, a growing subset."""
    import hybridgen.supervisor as supervisor

    handed = []

    base = supervisor.Supervisor

    class Recording(base):  # the environment it starts with, and each one it is given
        def __init__(self, kernels, environment, **kw):
            handed.append(environment.walls.copy())
            super().__init__(kernels, environment, **kw)

        @base.environment.setter
        def environment(self, environment):
            handed.append(environment.walls.copy())
            base.environment.fset(self, environment)

    monkeypatch.setattr(supervisor, "Supervisor", Recording)
    scenario = load_scenario(SCENARIOS / "explore_serpentine_tracked.yaml")
    record = run_scenario(scenario, kernels("tracked_car"), out_dir=tmp_path)
    truth = {tuple(w) for w in scenario.maze.walls.tolist()}
    sizes = [len(w) for w in handed]
    assert record.summary()["reached"] and len(handed) > 2
    assert sizes[0] < len(truth) and sizes == sorted(sizes) and sizes[-1] > sizes[0]
    assert all({tuple(w) for w in walls.tolist()} <= truth for walls in handed)
    assert sizes[-1] == len(record.walls_seen)


def test_a_sweep_with_a_missing_maze_fails_before_writing(tmp_path, capsys):
    scenario = (SCENARIOS / "explore_u_trap_tracked.yaml").read_text()
    scenario = scenario.replace("../models/", f"{ROOT}/examples/models/").replace("../mazes/u_trap", "gone")
    (tmp_path / "lost.yaml").write_text(scenario)
    (tmp_path / "sweep.yaml").write_text("scenarios: [lost.yaml]\ngrid: {controller.horizon: [1.0]}\n")
    status = main(["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "lost.yaml" in err[0] and "maze" in err[0]
    assert not (tmp_path / "out").exists()
