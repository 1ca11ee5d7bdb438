"""Stop timing with the on/off model: which stop (if any) of a lull the convex plan takes.

The convex scheduler's LP/QP relaxes the on/off decision (:mod:`.problem`, ``on_off="none"``):
its plan may leave ``P_min`` and come back at once, while a real stop costs the restart time
(``max(min_off_s, restart_hot_s)``, 60 s by default, :mod:`.onoff`) with nothing made, and a
restart from the start-up allowance. Over a 30-s horizon the plan cannot see that cost. The
result, on the lull winds of the README's hydrogen table, is a stop taken late (when the rotor
can no longer carry ``P_min``), after the deepest part of the lull, so that the restart comes
only after the wind has returned (seed 2, 9 m/s: 1.2 % of the offline optimum lost there).

:class:`StopPlanner` plans the stop timing as the offline optimum does, on a window that covers
the off time and the ramp after the restart: for every stop step ``j`` the plan can still reach
(the ramp-down to the shut-down allowance SD and the minimum on time served), and for "no
stop", the same convex problem is solved with that on/off pattern fixed
(:meth:`~.transcription.Transcription.fix_pattern`: on at P_min or more up to the stop, off for
the restart time, then relaxed again: stay off or start from the start-up allowance; "no stop":
on through the window); the best pattern decides. When the latest stop searched is the best, a
later one may be better still: nothing is decided, and the relaxed plan's move is kept. A fixed pattern is a convex problem, so the
search is exact over the single-stop patterns of the window (no binaries).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .backends.ipm import IpmBackend
from .onoff import earliest_stop_step
from .problem import SchedulingProblem
from .transcription import Transcription
from .types import PlantState

__all__ = ["StopPlanner", "StopChoice"]


@dataclass(frozen=True)
class StopChoice:
    """The pattern :meth:`StopPlanner.choose` picked.

    Attributes
    ----------
    stop_step : int or None
        Steps from now to the first off step (0: stop now); None: no stop in the window.
    p_first_pu : float
        That pattern's first power (pu).
    objective : float
        Its objective (normalised hydrogen, minimised).
    n_solves : int
        Patterns solved.
    """

    stop_step: int | None
    p_first_pu: float
    objective: float
    n_solves: int


class StopPlanner:
    """Single-stop pattern search over a window of ``n_off + n_after`` steps.

    Parameters
    ----------
    problem : SchedulingProblem
        The convex scheduler's problem (``on_off="none"``).
    n_on, n_off : int
        Minimum on time and off (restart) time, in steps.
    n_after : int
        Steps after the earliest restart that the window covers (the ramp back up).
    max_stop_step : int
        Latest stop step searched (steps from now).
    """

    def __init__(self, problem: SchedulingProblem, n_on: int, n_off: int, n_after: int,
                 max_stop_step: int):
        self.n_on, self.n_off = int(n_on), int(n_off)
        self.window = int(n_off + max(n_after, 1))
        self.max_stop_step = int(max(0, min(max_stop_step, n_after - 1)))
        self.tr = Transcription(problem, self.window)
        self.backend = IpmBackend(self.tr, warm_start=False)
        self._relaxed = None            # the relaxed bounds of the last update (Transcription)
        self.limits = problem.limits

    def earliest_stop(self, state: PlantState) -> int:
        """First step from now at which a stop is allowed (from SD, minimum on time served)."""
        lim = self.limits
        return earliest_stop_step(state.p_ael_pu, lim.shutdown_pu, lim.ramp_step_pu, self.n_on,
                                  state.steps_in_state)

    def _solve(self, state: PlantState, v, on, free=None, warm: bool = False
               ) -> tuple[float, float, bool]:
        """Objective, first power and success of the window with pattern ``on`` fixed;
        ``warm``: another pattern of the same instant and forecast as the last call (the
        update's bounds restored instead of recomputed; the solve starts from the previous
        pattern's solution, cold if that does not converge)."""
        if warm:
            self.tr.set_bounds(self._relaxed)
        else:
            self.tr.update(state.p_ael_pu, True, state.omega_pu, v)
            self._relaxed = self.tr.bounds()
            self.backend.reset()
        self.tr.fix_pattern(on, free)
        x, status, obj = self.backend.solve(same_step=True)
        if status != "optimal":
            return np.inf, 0.0, False
        return float(obj), float(x[self.tr.blocks["p"][0]]), True

    def choose(self, state: PlantState, forecast) -> StopChoice | None:
        """The best single-stop pattern from an on state; None when no stop is reachable, or
        when the latest stop searched is the best (undecided).

        ``forecast``: wind (m/s) from the coming step, its last value held to the window.
        """
        j0 = self.earliest_stop(state)
        if not state.ael_on or j0 > self.max_stop_step:
            return None
        f = np.asarray(forecast, dtype=float).ravel()
        v = f[np.minimum(np.arange(self.window), f.size - 1)]
        on = np.ones(self.window, dtype=bool)
        best = self._solve(state, v, on) + (None,)
        n = 1
        for j in range(j0, self.max_stop_step + 1):
            on = np.ones(self.window, dtype=bool)
            on[j:] = False
            free = np.zeros(self.window, dtype=bool)
            free[j + self.n_off:] = True          # after the off time: stay off or start
            obj, p1, ok = self._solve(state, v, on, free, warm=True)
            n += 1
            if ok and obj < best[0]:
                best = (obj, p1, ok, j)
        if not np.isfinite(best[0]) or best[3] == self.max_stop_step:
            # the latest stop searched is best: a later one (not searched) may be better
            # still, so nothing is decided yet (a calm beyond the searched stops must not pull
            # the power down early)
            return None
        return StopChoice(best[3], best[1], best[0], n)
