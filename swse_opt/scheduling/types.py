"""Data types of the scheduler interface: setpoints, measured state, projections, statuses.

Powers in pu of the system base ``P_base`` (the DFIG rating), speeds in pu, times in s.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

__all__ = ["ACCEPTED_STATUS", "Setpoint", "PlantState", "Projection", "slack_status",
           "fallback_message", "fallback_reason"]

ACCEPTED_STATUS = ("optimal", "soft", "infeasible-soft")
"""Statuses of ``_solve`` whose setpoint is used; anything else triggers the fallback.
``"soft"``: optimal, a soft constraint active later in the horizon; ``"infeasible-soft"``:
optimal, but the first step itself needs slack (an infeasible instant: the least-violation
plan is used, then projected)."""


@dataclass(frozen=True)
class Setpoint:
    """One scheduler decision, held over the next step.

    Attributes
    ----------
    p_ael_ref_pu : float
        Electrolyzer power (pu), after projection.
    p_dfig_ref_pu : float
        DFIG power that delivers it through the chain losses (pu), 0 when off.
    beta_ref_deg : float
        Minimum pitch requested for curtailment (deg); the speed limit is held on top of it.
    ael_on : bool
        Electrolyzer connected.
    mode : str
        ``"N"`` (tracking the MPPT power) or ``"E"`` (curtailing, ramp-held, off).
    status : str
        ``"optimal"``, ``"soft"``, ``"infeasible-soft"``, ``"fallback"``, ``"infeasible-safe"``.
    message : str
        Reason for a fallback / projection, empty when there is nothing to say.
    solve_time_s : float
        Wall time of ``_solve`` (s).
    """

    p_ael_ref_pu: float
    p_dfig_ref_pu: float
    beta_ref_deg: float
    ael_on: bool
    mode: str
    status: str
    message: str
    solve_time_s: float


@dataclass(frozen=True)
class PlantState:
    """Measured state at the start of a step.

    Attributes
    ----------
    t_s : float
        Time (s).
    omega_pu : float
        Rotor (generator) speed (pu).
    p_ael_pu : float
        Electrolyzer power during the last step (pu).
    ael_on : bool
        Electrolyzer connected.
    v_wind_mps : float
        Measured wind speed (m/s), held over the coming step by the scheduling plant.
    steps_in_state : int
        Steps the electrolyzer has been in its present on/off state (default: long ago); the
        minimum on/off and restart times (:mod:`.onoff`) count them.
    cold : bool
        Off and cold: a restart needs the cold restart time.
    stack_hot : bool or None
        The stack's thermal state where a thermal model tracks it (the annual engine: at or
        above the hot limit, or held in hot standby); None: not tracked. Prices a start as
        cold when False (option ``cold_start_cost_kg``, :mod:`.start_price`); the restart
        time does not depend on it.
    beta_deg : float or None
        Measured pitch (deg) at the start of the step, where the pitch's rate limit counts
        from; None: not measured (no pitch lead, :func:`~.plant.lead_pitch`).
    """

    t_s: float
    omega_pu: float
    p_ael_pu: float
    ael_on: bool
    v_wind_mps: float
    steps_in_state: int = 10 ** 9
    cold: bool = False
    stack_hot: bool | None = None
    beta_deg: float | None = None


@dataclass(frozen=True)
class Projection:
    """Result of :func:`project_setpoint`.

    Attributes
    ----------
    p_ael_pu : float
        Feasible electrolyzer power (pu).
    ael_on : bool
    feasible : bool
        False when no setpoint met every limit and the electrolyzer was tripped (p = 0).
    changed : bool
        Whether the reference was moved.
    reason : str
    """

    p_ael_pu: float
    ael_on: bool
    feasible: bool
    changed: bool
    reason: str


def slack_status(s, tol: float = 1e-6) -> tuple[str, str]:
    """Status from the soft-constraint slack: infeasible first step, later, or none."""
    if s[0] > tol:
        return "infeasible-soft", f"soft constraint violated at the first step by {s[0]:.3g}"
    if np.any(s > tol):
        k = int(np.argmax(s > tol))
        return "soft", f"soft constraint active from step {k} (max {float(s.max()):.3g})"
    return "optimal", ""


def fallback_message(name: str, *, exception: BaseException | None = None,
                     status: str | None = None, detail: str = "",
                     overrun_ms: tuple[float, float] | None = None) -> str:
    """Why ``Scheduler.step`` fell back: a solver exception, an unusable status or an overrun.

    The three forms are the ones :func:`fallback_reason` classifies.
    """
    if exception is not None:
        return f"{name} failed: {type(exception).__name__}: {exception}"
    if status is not None:
        return f"{name} returned status {status!r}: {detail}"
    if overrun_ms is not None:
        return f"{name} overran: {overrun_ms[0]:.3g} ms > {overrun_ms[1]:.3g} ms"
    raise ValueError("fallback_message needs an exception, a status or an overrun")


_FALLBACK = re.compile(r"^\S+ (?:failed: (?P<exc>\w+)|returned status (?P<st>'[^']*'): "
                       r"(?P<msg>[^;]*)|(?P<over>overran))")
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def fallback_reason(message: str) -> str:
    """Short, countable reason of a :func:`fallback_message` (numbers replaced by ``#``).

    ``"solver exception RuntimeError"``, ``"status 'solver-error': OSQP: primal infeasible"``,
    ``"solve time over max_solve_time_s"``, or ``"other"``.
    """
    m = _FALLBACK.match(message or "")
    if m is None:
        return "other"
    if m["exc"]:
        return f"solver exception {m['exc']}"
    if m["st"]:
        detail = _NUMBER.sub("#", m["msg"].strip())
        return f"status {m['st']}: {detail}" if detail else f"status {m['st']}"
    return "solve time over max_solve_time_s"
