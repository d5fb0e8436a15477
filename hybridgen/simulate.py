"""Closed-loop runs: the supervisor drives the plant, and the run record is written as it goes."""

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .plant import Plant
from .record import RecordWriter, RunRecord, Sample, run_metadata, senses
from .supervisor import Supervisor

__all__ = ["run_scenario", "SAMPLE_DT", "HookError"]

SAMPLE_DT = 0.01  # s, the largest gap between trajectory samples
# Wall margins are clamped at this clearance during the search: a clamp of c certifies a dwell of
# up to 2c / (body speed) in one step, enough for t_max, and keeps the grid query small.
SEARCH_CLEARANCE_CAP = 0.5  # m
SENSE_DT = 0.05  # s, how often the sensor looks during a dwell
STALL_S, STALL_PROGRESS = 3.0, 0.2  # s, m: less progress than this along the cost-to-go is a stall
STALL_NODES = 50_000  # budget of the widened search (its best trace so far is used)
PATH_DT = 0.05  # s, spacing of the points recorded along a decision's predicted trace


class HookError(ScenarioError):
    """The scenario's hook raised; the run record up to that point is still written."""


def _explorer(scenario, walls):
    """Give the scenario's Explorer (sensing and waypoints), or None when it has neither."""
    if not senses(scenario):
        return None
    from .explore import Explorer

    model, maze = scenario.model, scenario.maze
    if maze.bounds is not None:
        bounds = maze.bounds
    else:
        lo = np.minimum(walls[:, :2], walls[:, 2:]).min(axis=0) - 1.0
        hi = np.maximum(walls[:, :2], walls[:, 2:]).max(axis=0) + 1.0
        bounds = (lo[0], lo[1], hi[0], hi[1])
    goal = (scenario.goal.get(model.body.pose[0], 0.0), scenario.goal.get(model.body.pose[1], 0.0))
    opts = scenario.explore or {}
    return Explorer(walls, bounds, goal, model.body, sense_range=scenario.sensing,
                    resolution=opts.get("resolution", 0.1), clearance=opts.get("clearance", 0.1) + scenario.safety)


def _clearance(kernels, mode, x, probe):
    """Give the body's true clearance from the walls at x (m, clamped by the probe's cap)."""
    inv = kernels.model.mode(mode).invariants
    k = next(i for i, v in enumerate(inv) if v.is_collision)
    return float(kernels.margins(mode, x, probe)[k])


def _goal_distance(scenario, names, x):
    return math.sqrt(sum((x[names[k]] - v) ** 2 for k, v in scenario.goal.items()))


def _without_idling(sup, mode, x, decision):
    """``decision`` of a stall search, its idle start dropped.

    When the least-cost trace begins by waiting in a mode that does not move (a stopped car
    turning its wheels waits as cheaply now as later), the receding horizon would put the move
    off at every decision; search again with the trace's next mode as the first move.
    """
    trace = decision.trace
    if trace is None or len(trace.modes) < 2 or trace.modes[0] != mode or decision.forced:
        return decision
    if not np.allclose(sup.kernels.flow(mode, x, trace.dwells[0], sup.environment), x, rtol=0.0, atol=1e-12):
        return decision
    move = sup.decide(decision.time, mode, x, forced=trace.modes[1])
    if move.trace is None:
        return decision
    return replace(move, forced=False)


def _trace_path(kernels, environment, mode, x, trace, t_run):
    """Give the body's predicted (x, y) along ``trace`` from ``x`` in ``mode`` (n x 2, m), or None.

    The plant runs ``t_run`` on in ``mode`` first; switches apply their transition's action.
    """
    model = kernels.model
    if trace is None or model.body is None:
        return None
    index = {s.name: i for i, s in enumerate(model.states)}
    points, prev = [x], mode
    for q, dwell in ([(mode, t_run)] if t_run > 0 else []) + list(zip(trace.modes, trace.dwells)):
        if q != prev:
            moved = kernels.transition(prev, q, x, environment)
            x = x if moved is None else moved
        n = max(1, int(math.ceil(dwell / PATH_DT - 1e-9)))
        xs = kernels.flow(q, np.repeat(x[None, :], n, axis=0), np.linspace(0.0, dwell, n + 1)[1:], environment)
        points.extend(xs)
        x, prev = xs[-1], q
    return np.array(points)[:, [index[model.body.pose[0]], index[model.body.pose[1]]]]


def run_scenario(scenario, kernels, out_dir=None, progress=None, reference=False, hook=None, command=None):
    """Run the closed loop of ``scenario`` with compiled ``kernels``.

    Parameters
    ----------
    out_dir : path, optional
        Write the run folder here as the run goes (see :mod:`hybridgen.record`).
    progress : callable, optional
        Called after each decision with (simulated time, decisions, distance to goal).
    hook : callable, optional
        Called as ``hook(scenario, t, mode, x)`` when no trace exists; may return a dict with
        a new ``safety`` (m) to relax the constraint, or None to stay stopped.
    command : str, optional
        The command line summary.json records (default: this process's).

    Returns
    -------
    RunRecord
    """
    model = kernels.model
    names = {s.name: i for i, s in enumerate(model.states)}
    record = RunRecord(scenario, meta=run_metadata(kernels, scenario, command),
                       folder=None if out_dir is None else Path(out_dir))
    writer = RecordWriter(out_dir, scenario) if out_dir is not None else None
    params = dict(scenario.parameters)
    safety = scenario.safety
    walls = scenario.maze.walls if scenario.maze is not None else None
    plant = Plant(kernels, scenario.noise, params)
    schedule = sorted(scenario.schedule)

    explorer = _explorer(scenario, walls)

    def cost_field():
        return explorer.field() if explorer is not None and scenario.explore else None

    def known():
        """The walls the controller knows: all of them, or those seen so far."""
        return explorer.known_walls if explorer is not None else walls

    def environment():
        return kernels.environment(known(), params, safety=safety,
                                   clearance_cap=max(SEARCH_CLEARANCE_CAP, 2 * safety), field=cost_field())

    def supervisor():
        return Supervisor(kernels, environment(), horizon=scenario.horizon, t_min=scenario.t_min,
                          t_max=scenario.t_max, t_run=scenario.t_run, reference=reference)

    sup = supervisor()
    probe = kernels.environment(walls, params, safety=0.0)  # true clearance, without the safety margin
    progress_log = []  # (t, cost-to-go at the pose) while exploring

    def stalled(now, state):
        pose = [state[names[n]] for n in model.body.pose]
        value = explorer.distance(pose[0], pose[1])
        progress_log.append((now, value))
        while progress_log and progress_log[0][0] < now - STALL_S:
            progress_log.pop(0)
        return (progress_log[-1][0] - progress_log[0][0] >= 0.9 * STALL_S
                and min(v for _, v in progress_log) > progress_log[0][1] - STALL_PROGRESS)

    x = np.array([scenario.start[s.name] for s in model.states], dtype=float)
    mode = scenario.start_mode
    forced = None
    t = 0.0
    min_clear = math.inf
    # The sensor looks at the end of every step of a dwell, so the state a decision starts from
    # has been sensed already (``sensed``), in ``sensed_ms``, and new walls may be waiting to be
    # planned with (``fresh``): that look belongs to the decision's latency, state in to command out.
    sensed, sensed_ms, fresh = False, 0.0, False
    known_before = np.zeros(len(walls), dtype=bool) if explorer is not None else None

    def emit(ts, mode_name, xs):
        nonlocal min_clear
        for tt, xx, uu in zip(ts, xs, plant.controls(mode_name, xs)):
            record.samples.append(Sample(float(tt), mode_name, xx, uu))
            if writer:
                writer.sample(record.samples[-1])
        if model.has_collision and walls is not None:
            m = kernels.margins(mode_name, xs, probe)
            coll = [i for i, inv in enumerate(model.mode(mode_name).invariants) if inv.is_collision]
            if coll:
                min_clear = min(min_clear, float(m[:, coll[0]].min()))

    def advance(mode_name, x_start, duration, t_start):
        """Simulate the plant for ``duration`` in a mode; give the end state and stop if goal reached."""
        n = max(1, int(math.ceil(duration / SAMPLE_DT - 1e-9)))
        ts = np.linspace(0.0, duration, n + 1)[1:]
        xs = plant.advance(mode_name, x_start, ts, sup.environment)
        dist = np.array([_goal_distance(scenario, names, row) for row in xs])
        hit = np.nonzero((dist <= scenario.tolerance) & (t_start + ts >= scenario.goal_after))[0]
        if len(hit):
            k = hit[0] + 1
            emit(t_start + ts[:k], mode_name, xs[:k])
            record.reached, record.time_to_goal = True, float(t_start + ts[hit[0]])
            return xs[hit[0]]
        emit(t_start + ts, mode_name, xs)
        return xs[-1]

    try:
        emit([0.0], mode, np.array([x]))
        if _goal_distance(scenario, names, x) <= scenario.tolerance and scenario.goal_after == 0:
            record.reached, record.time_to_goal = True, 0.0
        while not record.reached and t < scenario.time_limit:
            state_in = time.perf_counter()
            rebuild = False
            while schedule and schedule[0][0] <= t + 1e-12:
                params.update(schedule.pop(0)[1])
                rebuild = True
            if explorer is not None:
                if not sensed:
                    fresh = explorer.sense([x[names[n]] for n in model.body.pose])
                rebuild |= fresh  # new walls: new environment, new cost-to-go
            if rebuild:
                sup = supervisor()
            search_start = time.perf_counter()
            decision = sup.decide(t, mode, x, forced)
            if explorer is not None and decision.trace is not None and stalled(t, x):
                # No progress along the cost-to-go for STALL_S: look twice as far ahead (with
                # coarser dwells, so the trace set stays small) to find the way out.
                far = Supervisor(kernels, sup.environment, horizon=2 * scenario.horizon,
                                 t_min=2 * scenario.t_min, t_max=scenario.t_max, t_run=scenario.t_run,
                                 max_nodes=STALL_NODES)
                wide = _without_idling(far, mode, x, far.decide(t, mode, x, forced))
                if wide.trace is not None:
                    decision = wide
            if decision.trace is None and safety > 0 and model.has_collision and walls is not None:
                # A disturbance pushed the plant inside its safety margin: plan once with the
                # margin it still has (never closer to a wall than it is now), but never with
                # less than half the configured margin: the rest absorbs what the model misses.
                clearance = _clearance(kernels, mode, x, probe)
                if 0.9 * clearance >= 0.5 * safety:
                    relaxed_sup = Supervisor(kernels, kernels.environment(
                        known(), params, safety=0.9 * min(safety, clearance),
                        clearance_cap=max(SEARCH_CLEARANCE_CAP, 2 * safety),
                        field=cost_field()),
                        horizon=scenario.horizon,
                        t_min=scenario.t_min, t_max=scenario.t_max, t_run=scenario.t_run,
                        reference=reference)
                    decision = relaxed_sup.decide(t, mode, x, forced)
                    record.relaxed += decision.trace is not None
            command_out = time.perf_counter()
            decision = replace(decision, latency_ms=sensed_ms + 1e3 * (command_out - state_in),
                               perception_ms=sensed_ms + 1e3 * (search_start - state_in))
            sensed, sensed_ms, fresh = False, 0.0, False
            record.decisions.append(decision)
            record.trace_paths.append(_trace_path(kernels, sup.environment, mode, x, decision.trace, scenario.t_run))
            new = []
            if explorer is not None:
                new = np.nonzero(explorer.seen & ~known_before)[0].tolist()
                known_before = explorer.seen.copy()
            record.new_walls.append(new)
            if writer:
                writer.decision(decision, record.trace_paths[-1], new)
            if decision.trace is None:
                record.blocked_stops += 1
                try:
                    relaxed = hook(scenario, t, mode, x) if hook else None
                except Exception as exc:  # user code: report it as a user error
                    raise HookError(f"the hook raised {type(exc).__name__}: {exc}", file=scenario.path,
                                    key="hook") from exc
                if model.safe_mode and mode != model.safe_mode:
                    mode, forced = model.safe_mode, None
                    emit([t], mode, np.array([x]))
                if relaxed and "safety" in relaxed and float(relaxed["safety"]) < safety:
                    safety = max(0.0, float(relaxed["safety"]))
                    sup = supervisor()
                    continue
                break
            x_switch = x
            if scenario.t_run > 0:
                x_switch = advance(mode, x, scenario.t_run, t)
                if record.reached:
                    break
            to_mode = decision.to_mode
            start = t + scenario.t_run
            run_for = decision.dwell - scenario.t_run
            if to_mode != mode:
                lag = min(plant.delay, run_for)
                if lag > 0:  # the actuator answers late: the old mode runs on
                    x_switch = advance(mode, x_switch, lag, start)
                    start, run_for = start + lag, run_for - lag
                    if record.reached:
                        break
                moved = kernels.transition(mode, to_mode, x_switch, sup.environment)
                x_switch = x_switch if moved is None else moved
            dwell_end = start + run_for
            if explorer is None:
                x = advance(to_mode, x_switch, run_for, start) if run_for > 0 else x_switch
            else:
                # The sensor runs on during the dwell: a wall that comes into view ends it early,
                # so the next decision plans with it (walls unseen at decision time were open space).
                x, now = x_switch, start
                while now < dwell_end - 1e-12 and not record.reached:
                    step = min(SENSE_DT, dwell_end - now)
                    x = advance(to_mode, x, step, now)
                    now += step
                    look = time.perf_counter()
                    fresh = explorer.sense([x[names[n]] for n in model.body.pose])
                    sensed, sensed_ms = True, 1e3 * (time.perf_counter() - look)
                    if fresh:
                        break
                dwell_end = now
            if record.reached:
                break
            forced = decision.trace.forced_next if dwell_end >= start + run_for - 1e-12 else None
            mode = to_mode
            t = dwell_end
            if progress:
                progress(t, len(record.decisions), _goal_distance(scenario, names, x))
    except KeyboardInterrupt:
        record.interrupted = "KeyboardInterrupt"
    except Exception as exc:  # a crashing hook still leaves a valid record
        record.interrupted = f"{type(exc).__name__}: {exc}"
        raise
    finally:
        record.min_clearance = None if min_clear == math.inf else min_clear
        record.collision = min_clear < 0
        if explorer is not None:
            record.walls_seen = [int(i) for i in np.nonzero(explorer.seen)[0]]
        if writer:
            writer.close(record.summary())
    return record
