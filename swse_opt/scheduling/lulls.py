"""The lull ahead: which stretch of the forecast a decision to bridge (or stop) is judged on.

A *lull* is a stretch of the forecast over which the wind cannot carry the electrolyzer's
lowest power ``P_min``: it starts at the first step whose available power (the steady MPPT
power less the chain losses, :meth:`~.problem.AvailabilityTable.p_avail`) is below ``P_min``
and ends at the first step after which the cumulative surplus ``sum(P_avail - P_min)`` counted
from its start is back at zero or above -- the wind has repaid the energy the rotor lent to
hold ``P_min`` through it. Dips separated by gaps too short to repay the first one are one lull
(the rotor cannot recover in between); a second lull after the repayment is a separate one.

Each bridge/stop decision is local to the *first* lull ahead (:func:`lull_window_steps`): the
rotor is asked to carry ``P_min`` from now to that lull's end (the projection's bridge check,
:func:`~.projection.project_setpoint`, and the NMPC's stop test), not over a fixed window. A
fixed window that reaches into a second lull the rotor cannot cross (issue 21: a 120-s window
at t = 201 s reached the lull at 303-321 s of the 8.5-m/s wind seed 20261215) refuses the
bridge of the first, crossable lull and forces a stop into it; the second lull is judged when
it is the first one ahead, and a stop for it is still legal then (from the shut-down allowance,
once the minimum on time is served).

Reach (derived from the limits, :func:`lull_reach_steps`): only lulls that start within the
horizon plus the restart time matter now (a later lull is judged by a later step; a stop then
costs the same restart time), and a lull is followed for at most the restart time beyond that:
a lull longer than the restart time that has not been repaid by then is judged as not
crossable (the check holds the forecast's last, in-lull value beyond the window; a stop at its
start restarts, hot, inside it).
"""

from __future__ import annotations

import numpy as np

from .safety import _jit
from .start_price import _gain, _table

__all__ = ["lull_window_steps", "lull_reach_steps", "best_start_delay"]


def lull_reach_steps(n_horizon: int, n_off: int, n_down: int) -> int:
    """Forecast steps a lull decision looks at: the lull must start within the horizon plus
    the restart time (``n_horizon + n_off``) and is followed to its end for at most the
    restart time and the descent to the shut-down allowance after that (``n_off + n_down``).

    Parameters
    ----------
    n_horizon, n_off, n_down : int
        Horizon, restart (minimum off) time and the descent from P_max to SD, in steps.

    Returns
    -------
    int
        Steps (>= 1).
    """
    return max(int(n_horizon) + 2 * int(n_off) + int(n_down), 1)


def lull_window_steps(avail_pu, p_min_pu: float, start_within: int) -> int:
    """Steps from now to the end of the first lull ahead (see the module docstring).

    Parameters
    ----------
    avail_pu : array_like
        Available electrolyzer power along the forecast (pu), the coming step first.
    p_min_pu : float
        Lowest electrolyzer power (pu).
    start_within : int
        Only a lull starting within this many steps counts.

    Returns
    -------
    int
        0 when no lull starts within ``start_within`` steps; the forecast's length when the
        lull has not ended by then; else the index of the first step after it.
    """
    a = np.asarray(avail_pu, dtype=float).ravel()
    low = np.flatnonzero(a[: max(int(start_within), 0)] < p_min_pu)
    if not low.size:
        return 0
    s = int(low[0])
    surplus = np.cumsum(a[s:] - p_min_pu)
    back = np.flatnonzero(surplus >= -1e-12)
    return int(a.size if not back.size else s + back[0] + 1)


def bridge_hold_steps(p_pu: float, ramp_step_pu: float, shutdown_pu: float, n_min_on_left: int,
                      n_lull: int) -> int:
    """Steps over which a bridge check holds the emergency descent from ``p_pu`` and then
    ``P_min``: the descent to the shut-down allowance (``ceil((p - SD) / ramp) + 1`` steps), the
    rest of the minimum on time (``n_min_on_left``) and the first lull ahead to its end
    (``n_lull``, :func:`lull_window_steps`), whichever is longest."""
    n_down = int(np.ceil(max(p_pu - shutdown_pu, 0.0) / max(ramp_step_pu, 1e-12) - 1e-12)) + 1
    return max(n_down, int(n_min_on_left), int(n_lull))


def lull_fragments(avail_pu, p_min_pu: float, start_within: int) -> list[tuple[int, int]]:
    """Every lull (start, end) of the forecast that starts within ``start_within`` steps, in
    order, each as :func:`lull_window_steps` delimits the first (its end: the step after the
    wind has repaid it; the forecast's length when it has not)."""
    a = np.asarray(avail_pu, dtype=float).ravel()
    out, t = [], 0
    while t < min(int(start_within), a.size):
        e = lull_window_steps(a[t:], p_min_pu, int(start_within) - t)
        if e == 0:
            break
        s = t + int(np.flatnonzero(a[t:] < p_min_pu)[0])
        out.append((s, t + e))
        t = t + e
    return out


def crossed_lulls(avail_pu, p_min_pu: float, start_within: int, crossable
                  ) -> tuple[int, tuple[int, int] | None]:
    """The lulls ahead the rotor crosses in sequence, and the first one it cannot.

    ``crossable(end)`` says whether the rotor carries the descent and ``P_min`` from now to
    ``end`` (steps). Returns ``(n_bridge, blocked)``: the end of the last lull of the leading
    run of lulls it crosses (0: none; the bridge window: the power is kept where all of them
    are crossed) and ``(start, end)`` of the first lull it cannot cross, or None.
    """
    n = 0
    for s, e in lull_fragments(avail_pu, p_min_pu, start_within):
        if not crossable(e):
            return n, (s, e)
        n = e
    return n, None


@_jit
def _wind_carries(a, p_min, t, n):
    """Whether the wind alone carries ``P_min`` from step ``t`` for ``n`` steps: the cumulative
    surplus ``sum(a - P_min)`` from there never below zero, the last value of ``a`` held."""
    s = 0.0
    last = a[a.size - 1]
    for k in range(t, t + n):
        s += (a[k] if k < a.size else last) - p_min
        if s < 0.0:
            return False
    return True


def wind_back_step(avail_pu, p_min_pu: float, after: int, n_min_on: int) -> int:
    """First step at or after ``after`` from which the wind alone carries P_min through the
    minimum on time (the cumulative surplus ``sum(P_avail - P_min)`` from there never below
    zero over ``n_min_on`` steps; the start rule must hold P_min that long, and this asks no
    energy of the rotor), the forecast's last value held; the forecast's length when none."""
    a = np.ascontiguousarray(avail_pu, dtype=float).ravel()
    n = max(int(n_min_on), 1)
    for t in range(max(int(after), 0), a.size):
        if _wind_carries(a, float(p_min_pu), t, n):
            return t
    return int(a.size)


def planned_lull_stop(avail_pu, p_min_pu: float, p_max_pu: float, start_within: int,
                      n_off: int, n_min_on: int, n_up: int, crossable) -> int | None:
    """Steps from now to the stop the first lull ahead that ``P_min`` cannot cross calls for,
    or None when every lull starting within ``start_within`` steps can be crossed.

    The lulls are taken in order (:func:`lull_fragments`); ``crossable(end)`` says whether the
    rotor carries the descent and ``P_min`` from now to ``end`` (steps), i.e. through that lull
    and the ones before it. For the first one it cannot cross, the stop is timed so that the
    restart time ends when the wind is back (:func:`wind_back_step`, ``t_back``): at
    ``t_back - n_off``, or later while a step on makes more than a step of the climb back
    costs (or as much: the later stop also spends the rotor's energy) -- a stop one step later delays the restart, and with it the whole climb, by a step,
    which loses about one step at the top of the climb: the largest available power
    (clipped to ``[P_min, P_max]``) within the ``n_up`` steps the ramp from the start-up
    allowance to P_max needs after ``t_back``. An earlier stop gains nothing (the wind is not
    back). The result may be <= 0 (stop as soon as the ramp and the minimum on time allow);
    the projection keeps the stop legal.
    """
    a = np.asarray(avail_pu, dtype=float).ravel()
    blocked = crossed_lulls(a, p_min_pu, start_within, crossable)[1]
    if blocked is not None:
        s = blocked[0]
        t_back = wind_back_step(a, p_min_pu, s, n_min_on)
        top = a[min(t_back, a.size - 1):t_back + max(int(n_up), 1)]
        p_top = float(np.clip(top.max() if top.size else a[-1], p_min_pu, p_max_pu))
        j = t_back - int(n_off)
        while 0 <= j < s and min(a[j], p_max_pu) >= p_top:
            j += 1
        return j
    return None


@_jit
def _banked(avail, e, e_max, dt):
    """Rotor energy (pu s, electrolyzer side) after the stack is off over ``avail``: every
    step banks its available power, capped at ``e_max`` (the stint kernel at zero power)."""
    if avail.size == 0:
        return e
    pg = np.array([0.0, 1.0])
    return _gain(avail, 0.0, e, 0.0, False, 0.0, 0.0, 0.0, e_max, pg, np.zeros(2), dt,
                 np.inf)[2]


@_jit
def _stint(avail, e, p_start, p_min, p_max, r, e_max, pg, hg, dt):
    """``(h2_kg, end)`` of the stint a start at the first step of ``avail`` opens with rotor
    energy ``e`` (:mod:`.start_price`'s kernel): its hydrogen up to its end or the end of
    ``avail``, and the step after its last producing one (the step in which the rotor could
    not carry ``P_min``; ``avail.size`` when still running)."""
    n = avail.size
    if n == 0:
        return 0.0, 0
    h, _, _, state = _gain(avail, p_start, e, 0.0, True, p_min, p_max, r, e_max, pg, hg, dt,
                           np.inf)
    if state != 1:
        return h, n
    lo, hi = 0, n          # the shortest prefix on which the stint ends: bisection
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _gain(avail[:mid], p_start, e, 0.0, True, p_min, p_max, r, e_max, pg, hg, dt,
                 np.inf)[3] == 1:
            hi = mid
        else:
            lo = mid
    return h, hi - 1


@_jit
def _best_delay(a, e0, e_max, p_start, p_min, p_max, r, pg, hg, dt, n_off, n_delay, n_on):
    """Kernel of :func:`best_start_delay` (floats, ints and 1-D float arrays); the compiled
    annual engine calls it as it is."""
    if a.size == 0 or _wind_carries(a, p_min, 0, max(n_on, 1)):
        return 0        # the wind carries P_min now: not a start on banked energy
    best_j, best_h = 0, -np.inf
    e = min(max(e0, 0.0), e_max)
    for j in range(0, min(n_delay, a.size - 1) + 1):
        if j > 0:
            e = _banked(a[j - 1:j], e, e_max, dt)
        h, end = _stint(a[j:], e, p_start, p_min, p_max, r, e_max, pg, hg, dt)
        end += j
        if end + n_off < a.size:
            # the stint leaves the rotor empty (E < 0 at P_min: 0); the restart time banks
            e2 = _banked(a[end:end + n_off], 0.0, e_max, dt)
            h += _stint(a[end + n_off:], e2, p_start, p_min, p_max, r, e_max, pg, hg, dt)[0]
        if h > best_h + 1e-12:
            best_j, best_h = j, h
    return best_j


def best_start_delay(avail_pu, e_rotor_pu_s: float, e_rotor_max_pu_s: float, p_start_pu: float,
                     p_min_pu: float, p_max_pu: float, ramp_step_pu: float, p_grid_pu,
                     h2_grid_kg_s, dt_s: float, n_off: int, n_delay: int,
                     n_min_on: int = 0) -> int:
    """Delay (steps) of a start, ``0 .. n_delay``, whose plan makes the most hydrogen over the
    forecast.

    The plan of delay ``j``: the stack stays off for ``j`` steps while the rotor banks the
    available power (its usable kinetic energy, above ``omega_B`` and at most at ``omega_C``,
    rises), then starts and runs the stint of :mod:`.start_price` (the power follows the
    available power within the load range at the ramp limit, the rotor's energy takes the
    difference; it ends where the rotor cannot carry ``P_min``); after a stint that ends
    inside the forecast the stack is off for the restart time ``n_off`` (banking again) and
    starts once more, the second stint counted to the forecast's end. A start as soon as it
    is allowed can run the rotor empty before the wind is back and then wait out the restart
    time in the lull, where a start a little later, on more banked energy, would have
    carried through: the delay is worth it when its plan makes more hydrogen. Ties go to the
    earliest start. Only a start on banked energy is delayed: where the wind alone carries
    ``P_min`` through the minimum on time (:func:`wind_back_step`'s test) it is not delayed (the stint's greedy power would spend the rotor
    before a lull the projection's bridge carries it through: on 120 s of 10-m/s turbulence
    it delayed convex's first start by 52 s). Stints that hold ``P_min`` and bank the
    surplus (the longest a start can last) never called for a delay on the suite's low
    winds, where the stint's greedy power matched what the schedulers did.

    Parameters
    ----------
    avail_pu : array_like
        Available electrolyzer power along the forecast (pu), the coming step first.
    e_rotor_pu_s, e_rotor_max_pu_s : float
        Rotor energy usable now and at most (electrolyzer side, pu s).
    p_start_pu, p_min_pu, p_max_pu, ramp_step_pu : float
        Start-up power, load range and ramp per step (pu).
    p_grid_pu, h2_grid_kg_s : array_like
        Hydrogen rate (kg/s) on an increasing power grid (pu).
    dt_s : float
        Step (s).
    n_off : int
        Restart time after a stop (steps).
    n_delay : int
        Longest delay considered (steps).
    n_min_on : int
        Minimum on time (steps): a start the wind alone carries that long is not delayed.

    Returns
    -------
    int
        The delay (0: start now).
    """
    a = np.ascontiguousarray(avail_pu, dtype=float).ravel()
    pg, hg = _table(p_grid_pu, h2_grid_kg_s)
    return int(_best_delay(a, float(e_rotor_pu_s), float(e_rotor_max_pu_s), float(p_start_pu),
                           float(p_min_pu), float(p_max_pu), float(ramp_step_pu), pg, hg,
                           float(dt_s), int(n_off), int(n_delay), int(n_min_on)))
