"""Scenario files: the model, the maze, where the car starts, where it must go, and the controller."""

import importlib.util
from dataclasses import dataclass, field, replace
from os import PathLike
from pathlib import Path

import numpy as np
import sympy as sp

from hybridgen.codegen.constants import MAX_HORIZON_DWELLS
from hybridgen.errors import ScenarioError
from hybridgen.geometry import orient, pose_corners, segments_meet
from hybridgen.inputs.expr import ExprSyntaxError, parse_expr
from hybridgen.inputs.reader import Reader, optional
from hybridgen.inputs.source import read_source
from hybridgen.model.system import MAX_SECONDS, has_sign, load_model
from hybridgen.world.loaders import DEFAULT_CELL_SIZE, load_maze_file
from hybridgen.world.maze import Maze

__all__ = ["Scenario", "load_scenario", "load_hook"]


@dataclass(frozen=True)
class Scenario:
    """Everything a closed-loop run needs besides the compiled kernels."""
    path: str
    model: object
    maze: Maze | None
    start: dict
    start_mode: str
    goal: dict
    tolerance: float
    parameters: dict
    horizon: float
    t_min: float
    t_max: float
    t_run: float
    time_limit: float
    safety: float
    schedule: tuple = ()
    hook: str | None = None
    noise: dict = field(default_factory=dict)
    goal_after: float = 0.0
    sensing: float | None = None      # sensor range (m); None: the whole maze is known
    explore: dict | None = None       # cost-to-go grid options (see hybridgen.world.explore), or None
    deadline: float | None = None     # s from state in to command out; None: no limit
    plant: object = None              # EngineSpec of a physics-engine plant; None: the model's own flows


_TOP = ("model", "maze", "start", "goal", "parameters", "controller", "limits", "hook", "schedule",
        "description", "safety", "noise", "sensing", "explore", "plant")


def load_scenario(path: str | PathLike[str], overrides: dict | None = None) -> Scenario:
    """Read and validate a scenario file (paths inside are relative to it).

    ``overrides`` maps key paths (``controller.t_min``, ``goal.x``, ``safety``...) to values that
    replace the file's before it is validated, so a sweep's runs are checked as the file is; an
    error at an overridden key says so.
    """
    src = read_source(path, ScenarioError)
    overrides = dict(overrides or {})
    if isinstance(src.data, dict):
        for key, value in overrides.items():
            *groups, name = key.split(".")
            target = src.data
            for group in groups:
                target = target.setdefault(group, {}) if isinstance(target.get(group, {}), dict) else {}
            target[name] = value
    try:
        return _scenario(src, Path(path))
    except ScenarioError as exc:
        if exc.key in overrides:
            exc.message += f" (the value {overrides[exc.key]!r} is an override)"
        raise


def _scenario(src, path):
    r = _NumberReader(src)
    data = r.mapping(src.data, (), _TOP, required=("model", "start", "goal"))
    base = path.resolve().parent
    if data.get("description") is not None:
        r.text(data["description"], ("description",))

    def ref(key):
        value = data[key]
        if not isinstance(value, str):
            r.fail((key,), "expected a path relative to the scenario file")
        target = base / value
        if not target.is_file():
            r.fail((key,), f"no such file: {value}")
        return target

    model = load_model(ref("model"))
    maze, maze_start, maze_goals = _maze(src, data.get("maze"), base)
    states = [s.name for s in model.states]
    number, mapping = r.number, r.mapping

    start_raw = dict(mapping(data["start"], ("start",)))
    if start_raw.pop("from_maze", False):
        if maze_start is None or model.body is None:
            src.fail(("start", "from_maze"), "the maze file marks no start cell (S)")
        start_raw.setdefault(model.body.pose[0], maze_start[0])
        start_raw.setdefault(model.body.pose[1], maze_start[1])
    start = {}
    for key in start_raw:
        if key != "mode" and key not in states:
            src.fail(("start", key), f"{key!r} is not a state of model {model.name} (states: {', '.join(states)})")
    for s in states:
        if s not in start_raw:
            src.fail(("start",), f"missing a start value for state {s!r}")
        start[s] = number(start_raw[s], ("start", s))
    start_mode = start_raw.get("mode", model.safe_mode or model.modes[0].name)
    if start_mode not in [m.name for m in model.modes]:
        src.fail(("start", "mode"), f"unknown mode {start_mode!r}")

    goal_raw = dict(mapping(data["goal"], ("goal",)))
    if goal_raw.pop("from_maze", False):
        if not maze_goals or model.body is None:
            src.fail(("goal", "from_maze"), "the maze file marks no goal cells (G)")
        centre = np.mean(np.array(maze_goals), axis=0)
        goal_raw.setdefault(model.body.pose[0], float(centre[0]))
        goal_raw.setdefault(model.body.pose[1], float(centre[1]))
    goal = {}
    for key, value in goal_raw.items():
        if key in ("tolerance", "after"):
            continue
        if key not in states:
            src.fail(("goal", key), f"{key!r} is not a state of model {model.name}")
        goal[key] = number(value, ("goal", key))
    if not goal:
        src.fail(("goal",), "expected a target value for at least one state")
    tolerance = number(goal_raw.get("tolerance", 0.25), ("goal", "tolerance"), positive=True)
    goal_after = number(goal_raw.get("after", 0.0), ("goal", "after"), nonnegative=True)

    params = {}
    known = {p.name: p for p in model.parameters}
    for key, value in mapping(optional(data, "parameters", {}), ("parameters",)).items():
        if key not in known:
            src.fail(("parameters", key), f"{key!r} is not a parameter of model {model.name}")
        params[key] = _parameter(r, known[key], value, ("parameters", key))
    for p in model.parameters:  # the goal is stated once: parameters that follow it take its value
        if p.from_goal is None or p.from_goal not in goal:
            continue
        if p.name in params and params[p.name] != goal[p.from_goal]:
            src.fail(("parameters", p.name),
                     f"{params[p.name]:g} disagrees with goal.{p.from_goal} = {goal[p.from_goal]:g}; "
                     f"model {model.name} takes {p.name} from goal.{p.from_goal}, so state it there only")
        params[p.name] = _parameter(r, p, goal[p.from_goal], ("goal", p.from_goal))

    ctl = mapping(optional(data, "controller", {}), ("controller",),
                  ("horizon", "t_min", "t_max", "t_run", "deadline"))
    horizon = number(ctl.get("horizon", 1.0), ("controller", "horizon"), positive=True)
    t_min = number(ctl.get("t_min", model.t_min), ("controller", "t_min"), positive=True)
    t_max = number(ctl.get("t_max", model.t_max), ("controller", "t_max"), positive=True)
    t_run = number(ctl.get("t_run", 0.0), ("controller", "t_run"), nonnegative=True)
    for key, value in (("horizon", horizon), ("t_max", t_max)):
        if value > MAX_SECONDS:
            src.fail(("controller", key), f"expected at most {MAX_SECONDS:g} s, got {value:g}")
    if t_min > t_max:
        src.fail(("controller", "t_min"), f"t_min ({t_min:g} s) must not exceed t_max ({t_max:g} s)")
    if t_run > t_min:
        src.fail(("controller", "t_run"), f"t_run ({t_run:g} s) must not exceed t_min ({t_min:g} s)")
    if horizon / t_min > MAX_HORIZON_DWELLS:
        src.fail(("controller", "horizon"),
                 f"horizon / t_min must be at most {MAX_HORIZON_DWELLS} (trace length limit)")
    # The deadline: t_run by default (the paper's time to compute), none without t_run; null: none.
    if "deadline" in ctl:
        deadline = None if ctl["deadline"] is None else number(ctl["deadline"], ("controller", "deadline"),
                                                               positive=True)
    else:
        deadline = t_run if t_run > 0 else None

    limits = mapping(optional(data, "limits", {}), ("limits",), ("time",))
    time_limit = number(limits.get("time", 60.0), ("limits", "time"), positive=True)
    if time_limit > MAX_SECONDS:
        src.fail(("limits", "time"), f"expected at most {MAX_SECONDS:g} s, got {time_limit:g}")
    safety = number(data.get("safety", 0.0), ("safety",), nonnegative=True)

    schedule = []
    raw_schedule = r.items(optional(data, "schedule", []), ("schedule",), "{t: seconds, parameters: {...}}")
    for i, item in enumerate(raw_schedule):
        item = mapping(item, ("schedule", i), ("t", "parameters"))
        t = number(item.get("t"), ("schedule", i, "t"), nonnegative=True)
        values = {}
        for key, value in mapping(item.get("parameters", {}), ("schedule", i, "parameters")).items():
            if key not in known:
                src.fail(("schedule", i, "parameters", key), f"{key!r} is not a parameter")
            values[key] = _parameter(r, known[key], value, ("schedule", i, "parameters", key))
        schedule.append((t, values))

    hook = data.get("hook")
    if hook is not None:
        if not isinstance(hook, str) or ":" not in hook:
            src.fail(("hook",), "expected 'file.py:function' (relative to the scenario)")
        file_part = hook.split(":", 1)[0]
        if not (base / file_part).is_file():
            src.fail(("hook",), f"no such file: {file_part}")

    noise = {}
    noise_keys = ("heading", "position", "speed", "delay", "seed")
    for key, value in mapping(optional(data, "noise", {}), ("noise",), noise_keys).items():
        noise[key] = number(value, ("noise", key), nonnegative=True)
        if key == "seed":
            r.whole(value, ("noise", key))

    sensing = None
    if data.get("sensing") is not None:
        raw = mapping(data["sensing"], ("sensing",), ("range",))
        sensing = number(raw.get("range", 2.5), ("sensing", "range"), positive=True)
    explore = None
    if data.get("explore") is not None:
        raw = mapping(data["explore"], ("explore",), ("resolution", "clearance", "heading"))
        if maze is None or model.body is None:
            src.fail(("explore",), "exploring needs a maze and a model with a body")
        if "cost_to_go" not in str(model.cost):
            src.fail(("explore",), f"the cost of model {model.name} does not use cost_to_go(x, y)")
        explore = {"resolution": number(raw.get("resolution", 0.1), ("explore", "resolution"), positive=True),
                   "clearance": number(raw.get("clearance", 0.1), ("explore", "clearance"), nonnegative=True)}
        if raw.get("heading") is not None:
            keys = ("explore", "heading")
            heading = mapping(raw["heading"], keys, ("radius", "window", "cusp"), required=("radius",))
            if not _reads_heading(model.cost):
                src.fail(keys, f"the cost of model {model.name} does not read cost_to_go(x, y, theta): "
                               "a heading-aware cost-to-go needs the heading as its third argument")
            explore["heading"] = {
                "radius": number(heading["radius"], keys + ("radius",), positive=True),
                "window": number(heading.get("window", 3.0), keys + ("window",), positive=True),
                "cusp": number(heading.get("cusp", 0.5), keys + ("cusp",), nonnegative=True)}

    plant = None if data.get("plant") is None else _engine(r, data["plant"], base, model, safety, noise)
    sc = Scenario(str(path), model, maze, start, start_mode, goal, tolerance, params, horizon, t_min,
                  t_max, t_run, time_limit, safety, tuple(schedule), hook, noise, goal_after, sensing, explore,
                  deadline, plant)
    _check_geometry(src, sc)
    return sc


def _reads_heading(cost):
    """True when every ``cost_to_go`` call of the running cost ``cost`` has a third argument (the heading)."""
    calls = [f for f in cost.atoms(sp.Function) if f.func.__name__ == "cost_to_go"]
    return bool(calls) and all(len(f.args) == 3 for f in calls)


def _parameter(r, p, value, keys):
    """Read the value of model parameter ``p``; a declared sign must hold (the closed forms use it)."""
    value = r.number(value, keys)
    if not has_sign(value, p.sign):
        r.fail(keys, f"expected a {p.sign} number (the model declares {p.name} {p.sign}), got {value:g}")
    return value


class _NumberReader(Reader):
    """The shared reader; a scenario's numbers must be finite, as its messages say."""

    def number(self, value, keys, positive=False, nonnegative=False, at_most=None, what="a finite number"):
        return super().number(value, keys, positive, nonnegative, at_most, what)


MIN_ENGINE_RATE = 100.0  # Hz: at least one engine step between two trajectory samples (0.01 s)


def _engine(scenario_reader, raw, base, model, safety, noise):
    """Read ``plant: {engine: pybullet, robot:, rate:, walls:, pose:, motors:, states:, inflate:,
    redecide:, track:}`` into an EngineSpec; ``plant: {file:, inflate:, redecide:, track:}`` reads the
    robot's block (all but the three controller options) from a file relative to the scenario, so
    the scenarios of one robot share it."""
    from hybridgen.simulate.engine import ROBOTS, TRACKING_ERRORS, EngineSpec, Motor

    r, keys = scenario_reader, ("plant",)
    inflate = r.number(r.mapping(raw, keys).get("inflate", 0.0), keys + ("inflate",), nonnegative=True)
    redecide = r.number(raw.get("redecide", 0.0), keys + ("redecide",), nonnegative=True)
    track = r.flag(raw.get("track", True), keys + ("track",))
    options = ("inflate", "redecide", "track")
    if "file" in raw:
        r.mapping(raw, keys, ("file",) + options)
        name = r.text(raw["file"], keys + ("file",))
        if not (base / name).is_file():
            r.fail(keys + ("file",), f"no such file: {name}")
        src = read_source(base / name, ScenarioError)
        r, raw, keys = _NumberReader(src), src.data, ()
        allowed = ("engine", "robot", "rate", "walls", "pose", "motors", "states", "description")
    else:
        allowed = ("engine", "robot", "rate", "walls", "pose", "motors", "states") + options
    r.mapping(raw, keys, allowed, required=("engine", "robot", "pose", "motors"))
    if raw["engine"] != "pybullet":
        r.fail(keys + ("engine",), f"unknown engine {raw['engine']!r} (engines: pybullet)")
    if raw["robot"] not in ROBOTS:
        r.fail(keys + ("robot",), f"unknown robot {raw['robot']!r} (robots: {', '.join(ROBOTS)})")
    if model.body is None:
        scenario_reader.fail(("plant",), f"an engine plant needs a model with a body; model {model.name} has none")
    if noise:
        scenario_reader.fail(("noise",), "noise perturbs the model's own flows; with an engine plant the robot is "
                                         "the plant")
    n_joints = ROBOTS[raw["robot"]][1]
    rate = r.number(raw.get("rate", 240), keys + ("rate",), positive=True)
    if rate < MIN_ENGINE_RATE:
        r.fail(keys + ("rate",), f"expected at least {MIN_ENGINE_RATE:g} steps per second, got {rate:g}")
    walls = r.mapping(optional(raw, "walls", {}), keys + ("walls",), ("height", "thickness"))
    height = r.number(walls.get("height", 0.3), keys + ("walls", "height"), positive=True)
    thickness = r.number(walls.get("thickness", 0.02), keys + ("walls", "thickness"), positive=True)
    if safety < thickness / 2:
        scenario_reader.fail(("safety",), f"the engine's walls are {thickness:g} m thick: safety must cover their half "
                            f"thickness, {thickness / 2:g} m, got {safety:g}")

    def joints(value, at):
        items = r.items(value, at, "a list of joint indices")
        if not items:
            r.fail(at, "expected at least one joint index")
        for i, j in enumerate(items):
            if isinstance(j, bool) or not isinstance(j, int) or not 0 <= j < n_joints:
                r.fail(at + (i,), f"expected a joint index of {raw['robot']} (0 to {n_joints - 1})")
        return tuple(items)

    def expression(text, at, names):
        try:
            return parse_expr(r.text(text, at), names)
        except ExprSyntaxError as exc:
            r.fail(at, str(exc))

    pose = joints(raw["pose"], keys + ("pose",))
    inputs = {sym.name: sym for sym in [*model.state_symbols, *model.inputs, *model.parameter_symbols]}
    for sym in TRACKING_ERRORS:
        if sym.name in inputs:
            scenario_reader.fail(("plant",), f"model {model.name} names a symbol {sym.name!r}, which the motor "
                                             f"expressions read as a tracking error")
        inputs[sym.name] = sym
    motors = []
    for i, item in enumerate(r.items(raw["motors"], keys + ("motors",), "{joints:, velocity: or position:, force:}")):
        at = keys + ("motors", i)
        r.mapping(item, at, ("joints", "velocity", "position", "force", "max_velocity"), required=("joints", "force"))
        kinds = [k for k in ("velocity", "position") if k in item]
        if len(kinds) != 1:
            r.fail(at, "expected one of 'velocity' (rad/s) or 'position' (rad)")
        if kinds[0] == "position" and "max_velocity" not in item:
            r.fail(at, "a position motor needs 'max_velocity' (rad/s), its rate limit")
        if kinds[0] == "velocity" and "max_velocity" in item:
            r.fail(at + ("max_velocity",), "a velocity motor takes no max_velocity")
        rate_limit = (r.number(item["max_velocity"], at + ("max_velocity",), positive=True)
                      if "max_velocity" in item else None)
        motors.append(Motor(joints(item["joints"], at + ("joints",)), kinds[0],
                            expression(item[kinds[0]], at + (kinds[0],), inputs),
                            r.number(item["force"], at + ("force",), positive=True), rate_limit))
    measured = {f"{c}{j}": sp.Symbol(f"{c}{j}") for c in "qw" for j in range(n_joints)}
    states = {}
    for name, text in r.mapping(optional(raw, "states", {}), keys + ("states",)).items():
        if name not in [st.name for st in model.states] or name in model.body.pose:
            r.fail(keys + ("states", name), f"{name!r} is not a state of model {model.name} outside the pose "
                                            f"{', '.join(model.body.pose)}")
        states[name] = expression(text, keys + ("states", name), measured)
    for st in model.states:
        if st.name not in model.body.pose and st.name not in states:
            r.fail(keys + ("states",), f"missing how state {st.name!r} is measured (from the joints q<j>, w<j>)")
    block = {k: v for k, v in raw.items() if k != "description"}
    return EngineSpec(raw["robot"], rate, height, thickness, pose, tuple(motors), states, inflate, redecide, track,
                      {**block, "inflate": inflate, "redecide": redecide, "track": track})


def _maze(src, raw, base):
    """Read ``maze:`` (a path, or ``{file:, cell_size:, kind:, scale:}``): give (Maze, start, goals).

    ``scale`` multiplies every coordinate of the maze file (walls, bounds, its start and goal
    cells), so a maze drawn for one robot fits another of a different size."""
    if raw is None:
        return None, None, None
    cell, kind, keys, scale = DEFAULT_CELL_SIZE, None, ("maze",), 1.0
    if isinstance(raw, dict):
        for key in raw:
            if key not in ("file", "cell_size", "kind", "scale"):
                src.fail(("maze", key), f"unknown key {key!r} (allowed: file, cell_size, kind, scale)")
        cell = raw.get("cell_size", cell)
        kind = raw.get("kind")
        if "scale" in raw:
            scale = _NumberReader(src).number(raw["scale"], ("maze", "scale"), positive=True)
        raw, keys = raw.get("file"), ("maze", "file")
    if not isinstance(raw, str):
        src.fail(keys, "expected a path relative to the scenario file")
    target = base / raw
    if not target.is_file():
        src.fail(keys, f"no such file: {raw}")
    maze, start, goals = load_maze_file(target, cell_size=cell, kind=kind)
    if scale == 1.0:
        return maze, start, goals
    bounds = None if maze.bounds is None else tuple(scale * v for v in maze.bounds)
    return (replace(maze, walls=scale * maze.walls, bounds=bounds),
            None if start is None else tuple(scale * v for v in start),
            None if goals is None else [tuple(scale * v for v in g) for g in goals])


def _check_geometry(src, sc):
    """Reject a start pose inside a wall and a goal outside the maze bounds."""
    maze, body = sc.maze, sc.model.body
    if maze is None or body is None:
        return
    if maze.bounds is not None:
        px, py = body.pose[0], body.pose[1]
        xmin, ymin, xmax, ymax = maze.bounds
        for name, lo, hi in ((px, xmin, xmax), (py, ymin, ymax)):
            if name in sc.goal and not lo <= sc.goal[name] <= hi:
                src.fail(("goal", name), f"goal {name} = {sc.goal[name]:g} lies outside the maze bounds")
            if not lo <= sc.start[name] <= hi:
                src.fail(("start", name), f"start {name} = {sc.start[name]:g} lies outside the maze bounds")
    corners = [tuple(c) for c in pose_corners(body.corners, *(sc.start[n] for n in body.pose))]
    if _polygon_hits_walls(corners, maze.walls):
        src.fail(("start",), "the start pose puts the body across a wall")


def _polygon_hits_walls(corners, walls):
    """True when a wall meets the polygon's edges or lies inside it (touching counts)."""
    def inside(pt):
        signs = [orient(*corners[i], *corners[(i + 1) % 4], *pt) for i in range(4)]
        return all(v >= 0 for v in signs) or all(v <= 0 for v in signs)

    for x1, y1, x2, y2 in walls:
        if inside((x1, y1)) or inside((x2, y2)):
            return True
        for i in range(4):
            if segments_meet(*corners[i], *corners[(i + 1) % 4], x1, y1, x2, y2):
                return True
    return False


def load_hook(scenario):
    """Import the scenario's hook ``file.py:function``: user code, run only when asked for."""
    file_part, func = scenario.hook.split(":", 1)
    target = Path(scenario.path).resolve().parent / file_part
    spec = importlib.util.spec_from_file_location(f"hybridgen_hook_{target.stem}", target)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not callable(getattr(module, func, None)):
        raise ScenarioError(f"hook file defines no function {func!r}", file=scenario.path, key="hook")
    return getattr(module, func)
