"""The supervisor of Definition 4.3: decide the next switch from the least-cost predictive trace."""

import time
from dataclasses import dataclass

from .search import reference_search

__all__ = ["Supervisor", "Decision"]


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

    def __init__(self, kernels, environment, *, horizon, t_min, t_max, t_run=0.0, reference=False,
                 max_nodes=2_000_000):
        self.kernels = kernels
        self.environment = environment
        self.horizon, self.t_min, self.t_max, self.t_run = horizon, t_min, t_max, t_run
        self.reference = reference
        self.max_nodes = max_nodes

    def search(self, mode, x, forced=None):
        """Give the least-cost restricted H-predictive trace from ``mode`` at ``x``, or None."""
        if self.reference:
            return reference_search(self.kernels.model, self.kernels, mode, x, self.environment,
                                    horizon=self.horizon, t_min=self.t_min, t_max=self.t_max,
                                    forced=forced)
        return self.kernels.search(mode, x, self.environment, horizon=self.horizon, t_min=self.t_min,
                                   t_max=self.t_max, forced=forced, max_nodes=self.max_nodes)

    def decide(self, now, mode, x, forced=None):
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
