"""The supervisor of Definition 4.3 and the controller policy around it.

:class:`Supervisor` decides one switch from the least-cost restricted H-predictive trace.
:class:`Controller` is what runs at every control move: it keeps the environment the supervisor
plans in (the walls known, the parameters, the cost-to-go field, the safety margin), the forced
transition the last dwell ended on, and the policy for when the plain decision is not enough --
a wider look when the car makes no progress, no idling at the start of such a look, and a
reduced margin when a disturbance pushed the plant inside its own.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hybridgen.reference.search import reference_search

__all__ = ["Supervisor", "Decision", "Controller", "SEARCH_CLEARANCE_CAP", "STALL_S", "STALL_PROGRESS",
           "STALL_NODES"]

# Wall margins are clamped at this clearance during the search: a clamp of c certifies a dwell of
# up to 2c / (body speed) in one step, enough for t_max, and keeps the grid query small.
SEARCH_CLEARANCE_CAP = 0.5  # m
STALL_S, STALL_PROGRESS = 3.0, 0.2  # s, m: less progress than this along the cost-to-go is a stall
STALL_NODES = 50_000  # budget of the widened search (its best trace so far is used)


@dataclass(frozen=True)
class Decision:
    """One control move: at ``time`` (s), after ``t_run`` more in ``from_mode``, switch to ``to_mode``
    for ``dwell`` seconds. ``trace`` is None when every trace was blocked; ``forced`` marks a
    forced transition (the previous dwell ended on an invariant with a forced target).

    ``latency_ms`` is the time from state in to command out. :meth:`Supervisor.decide` gives the
    time of its own search; a closed-loop run replaces it with everything the controller did for
    the decision, of which ``perception_ms`` went to sensing, the cost-to-go update and the
    rebuilt wall grid before the search started."""
    time: float
    from_mode: str
    to_mode: str | None
    dwell: float
    cost: float
    trace: object
    latency_ms: float
    forced: bool = False
    perception_ms: float = 0.0

    @property
    def search_ms(self):
        """The part of the latency spent choosing the trace (ms): ``latency_ms - perception_ms``."""
        return self.latency_ms - self.perception_ms


class Supervisor:
    """Chooses switches of a controlled hybrid system by receding-horizon trace search.

    Parameters
    ----------
    kernels : Kernels
        The compiled model.
    environment : Environment
        Walls and parameter values.
    horizon, t_min, t_max : float
        H and the dwell bounds (s).
    t_run : float
        Time the supervisor is given to compute (s): the current mode runs on for ``t_run``.
    reference : bool
        Use the plain-Python reference search instead of the compiled one.
    """

    def __init__(self, kernels, environment, *, horizon: float, t_min: float, t_max: float, t_run: float = 0.0,
                 reference: bool = False, max_nodes: int = 2_000_000):
        self.kernels = kernels
        self.environment = environment
        self.horizon, self.t_min, self.t_max, self.t_run = horizon, t_min, t_max, t_run
        self.reference = reference
        self.max_nodes = max_nodes

    def search(self, mode: str, x: np.ndarray, forced: str | None = None):
        """Give the least-cost restricted H-predictive trace from ``mode`` at ``x``, or None."""
        if self.reference:
            return reference_search(self.kernels.model, self.kernels, mode, x, self.environment,
                                    horizon=self.horizon, t_min=self.t_min, t_max=self.t_max,
                                    forced=forced)
        return self.kernels.search(mode, x, self.environment, horizon=self.horizon, t_min=self.t_min,
                                   t_max=self.t_max, forced=forced, max_nodes=self.max_nodes)

    def decide(self, now: float, mode: str, x: np.ndarray, forced: str | None = None) -> Decision:
        """Give the :class:`Decision` at time ``now`` for the plant in ``mode`` at state ``x``.

        The search starts from the state predicted ``t_run`` ahead in the current mode.
        """
        start = time.perf_counter()
        x_switch = self.kernels.flow(mode, x, self.t_run, self.environment) if self.t_run > 0 else x
        trace = self.search(mode, x_switch, forced)
        latency = (time.perf_counter() - start) * 1e3
        if trace is None:
            return Decision(now, mode, None, 0.0, float("nan"), None, latency, forced is not None)
        to_mode, dwell = trace.first
        return Decision(now, mode, to_mode, dwell, trace.cost, trace, latency, forced is not None)


class Controller:
    """The high-level controller: a :class:`Supervisor` decision at every control move, with its policy.

    Parameters
    ----------
    kernels : Kernels
        The compiled model.
    horizon, t_min, t_max, t_run : float
        H, the dwell bounds and the computing time (s), as for :class:`Supervisor`.
    safety : float
        Clearance kept from every wall (m).
    reference : bool
        Decide with the plain-Python reference search.
    """

    def __init__(self, kernels, *, horizon: float, t_min: float, t_max: float, t_run: float = 0.0,
                 safety: float = 0.0, reference: bool = False):
        self.kernels = kernels
        self.horizon, self.t_min, self.t_max, self.t_run = horizon, t_min, t_max, t_run
        self.safety = safety
        self.reference = reference
        self.walls, self.parameters, self.field = None, {}, None
        self.forced = None      # the mode the last dwell's invariant forces next, or None
        self.relaxed = 0        # decisions planned with a reduced margin
        self._progress = []     # (t, cost-to-go at the pose) over the last STALL_S
        self.supervisor = None

    @property
    def environment(self):
        """The Environment the supervisor plans in."""
        return self.supervisor.environment

    def update(self, *, walls=None, parameters=None, field=None, safety=None):
        """Plan from now on with new walls (n x 4, m), parameter values, cost-to-go field or margin (m)."""
        if walls is not None:
            self.walls = walls
        if parameters is not None:
            self.parameters = dict(parameters)
        if field is not None:
            self.field = field
        if safety is not None:
            self.safety = safety
        self.supervisor = self._supervisor(self.safety)

    def _supervisor(self, safety, **options):
        env = self.kernels.environment(self.walls, self.parameters, safety=safety,
                                       clearance_cap=max(SEARCH_CLEARANCE_CAP, 2 * self.safety), field=self.field)
        settings = dict(horizon=self.horizon, t_min=self.t_min, t_max=self.t_max, t_run=self.t_run,
                        reference=self.reference)
        return Supervisor(self.kernels, env, **{**settings, **options})

    def decide(self, now: float, mode: str, x: np.ndarray, *, progress: float | None = None,
               clearance: Callable[[], float] | None = None) -> Decision:
        """Give the :class:`Decision` for the plant in ``mode`` at ``x`` at time ``now`` (s).

        ``progress`` is the cost-to-go at the pose (m) of an exploring run: when it has not fallen
        by STALL_PROGRESS over STALL_S, the decision looks twice as far ahead. ``clearance`` is a
        callable giving the body's true clearance (m): when every trace is blocked inside the
        safety margin, the decision is planned once with the margin the plant still has.
        """
        decision = self.supervisor.decide(now, mode, x, self.forced)
        if progress is not None and decision.trace is not None and self._stalled(now, progress):
            # No progress along the cost-to-go: look twice as far ahead (with coarser dwells, so
            # the trace set stays small) to find the way out.
            far = Supervisor(self.kernels, self.environment, horizon=2 * self.horizon, t_min=2 * self.t_min,
                             t_max=self.t_max, t_run=self.t_run, max_nodes=STALL_NODES)
            wide = self._without_idling(far, mode, x, far.decide(now, mode, x, self.forced))
            if wide.trace is not None:
                decision = wide
        if decision.trace is None and self.safety > 0 and clearance is not None:
            # A disturbance pushed the plant inside its safety margin: plan once with the margin
            # it still has (never closer to a wall than it is now), but never with less than half
            # the configured margin: the rest absorbs what the model misses.
            left = clearance()
            if 0.9 * left >= 0.5 * self.safety:
                decision = self._supervisor(0.9 * min(self.safety, left)).decide(now, mode, x, self.forced)
                self.relaxed += decision.trace is not None
        return decision

    def finished(self, decision: Decision, completed: bool) -> None:
        """Note that ``decision``'s dwell ended: ``completed`` when it ran to its end, so that the
        trace's forced successor (if any) is the next decision's forced transition."""
        self.forced = decision.trace.forced_next if completed and decision.trace is not None else None

    def fall_back(self) -> None:
        """Note that no trace exists: the plant goes to the safe mode with no forced transition."""
        self.forced = None

    def _stalled(self, now, value):
        log = self._progress
        log.append((now, value))
        while log and log[0][0] < now - STALL_S:
            log.pop(0)
        return log[-1][0] - log[0][0] >= 0.9 * STALL_S and min(v for _, v in log) > log[0][1] - STALL_PROGRESS

    @staticmethod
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
