"""The ramp-down reserve along the forecast: no setpoint from which only a trip is left.

A *trip* is a stop from above the shut-down allowance SD: an instantaneous ramp-down, the event
an alkaline stack least tolerates. It becomes unavoidable when the electrolyzer holds a power
the wind no longer carries and the rotor's kinetic energy runs out before the ramp limit has
brought the power down to SD. :func:`descent_is_safe` checks a candidate power against that:
the candidate is held over the coming step, then the **emergency descent** ``p_j = max(p - j r,
P_min)`` follows, held at P_min until the minimum on time has passed, then the stop (allowed
from SD); it is simulated on the scheduling rotor under the forecast wind (its last value held
beyond its end) and must keep the speed at or above ω_B at every step end while on.

This is a recursive guarantee: if the power of the last step passed the check, the first step of
its own descent passes it now, so a safe setpoint always exists -- exactly with a perfect
forecast on the scheduling plant (the check's aerodynamic power is the plant's less a margin,
and a rotor with more energy stays above one with less), approximately otherwise. The margin
(``margin``, a fraction of the aerodynamic power not counted on) covers the check's own
integration error on the scheduling plant and, in the closed loop, the scheduling model's error
against the simulated rotor (see :data:`RESERVE_MARGIN`).

The check integrates the kinetic energy ``K`` (pu s) with forward Euler on sub-steps and the
net aerodynamic power interpolated linearly on a speed grid (concave between grid points:
linear interpolation under-estimates it, a conservative error).
"""

from __future__ import annotations

import math

import numpy as np

from ..components.losses import dfig_power_for_ael_pu
from ..params import SystemParams
from .plant import net_aero_pu, rotor_constants
from .problem import Limits

__all__ = ["RESERVE_MARGIN", "descent_is_safe", "largest_safe_power", "descent_powers"]

RESERVE_MARGIN = 0.02
"""Default fraction of the modelled aerodynamic power the reserve does not count on.

Derivation (``studies/reserve_margin.py``): on the scheduling plant the check's own error
(Euler sub-steps, interpolation) is below 0.1 % of the aerodynamic power; against the simulated
rotor of the closed loop the scheduling model's aerodynamic power is high by the turbulence
within a step and the pitch and drive-train dynamics it leaves out -- measured there."""

_GRID = 41
_N_SUB = 4


def descent_powers(p_pu: float, lim: Limits, hold_steps: int = 0) -> np.ndarray:
    """Electrolyzer power of the candidate step and of the emergency descent after it (pu).

    ``hold_steps``: steps (the candidate's included) the electrolyzer must stay on before a stop
    is allowed (minimum on time still to serve). The sequence ends with the last step on; a
    stop after it is allowed (power at most SD and the on time served).
    """
    r = max(lim.ramp_step_pu, 1e-12)
    n_down = int(math.ceil(max(p_pu - lim.shutdown_pu, 0.0) / r - 1e-12)) + 1
    n = max(n_down, int(hold_steps), 1)
    return np.maximum(p_pu - r * np.arange(n), lim.p_min_pu)


def descent_is_safe(params: SystemParams, omega_pu: float, p_pu: float, winds, lim: Limits,
                    hold_steps: int = 0, margin: float = RESERVE_MARGIN) -> bool:
    """Whether holding ``p_pu`` for a step, then the emergency descent, keeps ω >= ω_B.

    Parameters
    ----------
    params : SystemParams
    omega_pu : float
        Speed at the start of the candidate step (pu).
    p_pu : float
        Candidate electrolyzer power (pu); <= 0 is always safe.
    winds : array_like
        Forecast wind (m/s), the candidate step first; the last value is held beyond it.
    lim : Limits
    hold_steps : int
        Minimum on time still to serve, in steps, the candidate's included.
    margin : float
        Fraction of the positive aerodynamic power not counted on.

    Returns
    -------
    bool
    """
    if p_pu <= 0.0:
        return True
    c = rotor_constants(params)
    pj = descent_powers(p_pu, lim, hold_steps)
    dj = np.asarray(dfig_power_for_ael_pu(pj, params.losses), dtype=float)
    w = np.asarray(winds, dtype=float).ravel()
    idx = np.minimum(np.arange(pj.size), max(w.size - 1, 0))
    wj = w[idx] if w.size else np.zeros(pj.size)
    w_lo, w_hi = 0.9 * c.omega_min, c.omega_max
    wg = np.linspace(w_lo, w_hi, _GRID)
    uniq, inv = np.unique(wj, return_inverse=True)
    a_u = np.asarray(net_aero_pu(params, wg[None, :], uniq[:, None]), dtype=float)
    a_u = a_u - margin * np.maximum(a_u, 0.0)
    return _simulate(c.M_s, omega_pu, c.omega_min, c.omega_max, w_lo,
                     (w_hi - w_lo) / (_GRID - 1), a_u.tolist(), inv.tolist(), dj.tolist(),
                     lim.dt_s)


def _simulate(M, omega0, w_min, w_max, w_lo, dw, a_rows, inv, d_seq, dt) -> bool:
    K = 0.5 * M * min(omega0, w_max) ** 2
    K_lo = 0.5 * M * w_min ** 2 * (1.0 - 1e-9)
    K_hi = 0.5 * M * w_max ** 2
    h = dt / _N_SUB
    g_last = _GRID - 1
    for j, d in enumerate(d_seq):
        row = a_rows[inv[j]]
        for _ in range(_N_SUB):
            w = math.sqrt(2.0 * K / M) if K > 0.0 else 0.0
            x = (w - w_lo) / dw
            if x <= 0.0:
                a = row[0]
            elif x >= g_last:
                a = row[g_last]
            else:
                i = int(x)
                f = x - i
                a = row[i] + f * (row[i + 1] - row[i])
            K = min(K + h * (a - d), K_hi)
        if K < K_lo:
            return False
    return True


def largest_safe_power(params: SystemParams, omega_pu: float, lo: float, hi: float, winds,
                       lim: Limits, hold_steps: int = 0, margin: float = RESERVE_MARGIN,
                       tol: float = 1e-4) -> float | None:
    """Largest power in ``[lo, hi]`` that :func:`descent_is_safe` accepts (bisection), or None.

    Safety is monotone in the power (a lower power leaves the rotor more energy at every later
    step), so bisection finds the boundary to ``tol`` (pu).
    """
    def ok(p):
        return descent_is_safe(params, omega_pu, p, winds, lim, hold_steps, margin)

    if ok(hi):
        return float(hi)
    if not ok(lo):
        return None
    a, b = lo, hi
    while b - a > tol:
        m = 0.5 * (a + b)
        if ok(m):
            a = m
        else:
            b = m
    return float(a)


class ReserveBand:
    """Pessimistic wind for the reserve: the forecast less ``z`` times the measured spread of
    wind *drops* over each lead time.

    The spread at lead ``j`` steps is the root mean square of the negative part of
    ``v_t - v_{t-j}`` over the measured history (doubled: one side of a symmetric spread),
    accumulated causally by :meth:`observe`; while fewer than ``min_samples`` differences are
    known it is the IEC normal-turbulence (class A) spread with the Kaimal structure function's
    ``(lag / T)^(1/3)`` growth, ``T = 340.2 m / V`` (an a-priori guess, replaced by data).

    Parameters
    ----------
    n_lead : int
        Leads kept (steps).
    dt_s : float
        Step (s).
    z : float
        Multiple of the spread subtracted; 0 trusts the forecast (perfect forecast).
    min_samples : int
    """

    def __init__(self, n_lead: int, dt_s: float, z: float = 3.0, min_samples: int = 30):
        self.n, self.dt, self.z, self.min_samples = int(n_lead), float(dt_s), float(z), min_samples
        self.reset()

    def reset(self) -> None:
        """Forget the measured history."""
        self._hist = np.zeros(self.n)
        self._k = 0
        self._sq = np.zeros(self.n)
        self._cnt = np.zeros(self.n)

    def observe(self, v_mps: float) -> None:
        """Record one measured wind sample (m/s), one per step."""
        v = float(v_mps)
        k = self._k
        if k > 0:
            lags = np.arange(1, min(k, self.n - 1) + 1)
            past = self._hist[(k - lags) % self.n]
            self._sq[lags] += np.minimum(v - past, 0.0) ** 2
            self._cnt[lags] += 1
        self._hist[k % self.n] = v
        self._k = k + 1

    def spread(self, v_now_mps: float) -> np.ndarray:
        """Spread of the wind drop (m/s) at leads 0 .. n_lead - 1."""
        from ..wind import ntm_sigma

        j = np.arange(self.n)
        V = max(float(v_now_mps), 3.0)
        prior = float(ntm_sigma(V, "A")) * math.sqrt(2.0) * np.minimum(
            j * self.dt / (340.2 / V), 1.0) ** (1.0 / 3.0)
        meas = np.sqrt(2.0 * self._sq / np.maximum(self._cnt, 1.0))
        return np.where(self._cnt >= self.min_samples, meas, prior)

    def winds(self, forecast, v_now_mps: float) -> np.ndarray:
        """Reserve wind (m/s) over ``n_lead`` steps: forecast (last value held) less the band."""
        f = np.asarray(forecast, dtype=float).ravel()
        f = f[np.minimum(np.arange(self.n), f.size - 1)]
        if self.z <= 0.0:
            return f
        return np.maximum(f - self.z * self.spread(v_now_mps), 0.0)


def _one_step_ok(params: SystemParams, omega_pu: float, v_mps: float, p_pu: float,
                 dt_s: float) -> bool:
    """One step at ``p_pu`` on the scheduling rotor (RK4, fine pitch) ends at or above ω_B."""
    from .plant import rotor_step

    d = float(dfig_power_for_ael_pu(p_pu, params.losses))
    return rotor_step(params, omega_pu, v_mps, 0.0, d, dt_s) >= params.turbine.omega_B - 1e-9


def danger_reason(params: SystemParams, omega_pu: float, v_mps: float) -> str:
    """Why the plant is in danger (a stop from any power allowed), or ``""``.

    Overspeed: the speed at or above ``protection.omega_trip``; cut-out: the wind at or above
    the turbine's cut-out speed when the parameter set has one (``turbine.v_cut_out``).
    """
    if omega_pu >= params.protection.omega_trip:
        return f"overspeed: {omega_pu:.4g} pu >= omega_trip = {params.protection.omega_trip:.4g} pu"
    v_out = getattr(params.turbine, "v_cut_out", None)
    if v_out is not None and v_mps >= v_out:
        return f"cut-out: wind {v_mps:.3g} m/s >= {v_out:.3g} m/s"
    return ""


def project_with_reserve(params: SystemParams, state, p_ref: float, dt_s: float,
                         want_on: bool | None, lim: Limits, forecast=None, reserve_winds=None,
                         onoff=None, margin: float = RESERVE_MARGIN):
    """Project a power reference onto the ramp, range, on/off and no-trip rules.

    Feasible set of the next step (``r = ramp dt``): on before, ``[max(P_min, p_prev - r),
    min(P_max, p_prev + r)]``, plus 0 when ``p_prev <= SD`` and the minimum on time is served;
    off before, 0, or ``[P_min, min(SU, P_max)]`` once the restart time has passed. Within it:

    1. *bridge* (while on and wanting on): the largest power up to the reference from which the
       emergency descent of :func:`descent_is_safe`, held at P_min for the restart time after
       it, keeps the rotor above ω_B under the nominal ``forecast`` -- a lull ahead is met with
       the power lowered early enough to stay on through it (a stop would cost the restart
       time); when no such power exists the reference is kept;
    2. *no trip*: the largest power up to that from which the plain emergency descent is safe
       under the pessimistic ``reserve_winds`` (:class:`ReserveBand`); when none exists the
       electrolyzer descends at the ramp limit ("reserve exhausted");
    3. a stop only from SD (minimum on time served, or the rotor cannot carry P_min for one
       more step: "forced stop", recorded) -- or from any power in danger (:func:`danger_reason`)
       or when one step at the lowest allowed power would pull the rotor below ω_B ("trip",
       ``feasible = False``; impossible with a perfect forecast on the scheduling plant);
    4. a start only once the restart time has passed and P_min can be held for the minimum on
       time under the nominal forecast and one step under the reserve winds.

    ``state`` is a :class:`PlantState`; its ``steps_in_state`` (steps in the present on/off
    state, default "long ago") gives the dwell times. Returns a :class:`Projection`.
    """
    from .base import Projection
    from .onoff import onoff_limits

    ol = onoff if onoff is not None else onoff_limits(params)
    n_on, n_off = ol.steps(dt_s, cold=bool(getattr(state, "cold", False)))
    steps = int(getattr(state, "steps_in_state", 10 ** 9))
    p_ref = float(p_ref) if math.isfinite(p_ref) else 0.0
    r = lim.ramp_step_pu
    p_prev = float(state.p_ael_pu)
    was_on = bool(state.ael_on) and p_prev > 0.0
    if want_on is None:
        want_on = p_ref >= 0.5 * lim.p_min_pu and p_ref > 0.0
    v0 = float(state.v_wind_mps)
    nom = np.asarray([v0] if forecast is None else forecast, dtype=float)
    pes = nom if reserve_winds is None else np.asarray(reserve_winds, dtype=float)
    w0 = float(state.omega_pu)

    def out(p, on, ok=True, why=""):
        return Projection(float(p), bool(on), ok, abs(p - p_ref) > 1e-12 or on != want_on, why)

    def largest(lo, hi, winds, hold):
        return largest_safe_power(params, w0, lo, hi, winds, lim, hold, margin)

    danger = danger_reason(params, w0, v0)
    if not was_on:
        if not want_on or danger:
            return out(0.0, False, True, danger)
        if steps < n_off:
            return out(0.0, False, True, f"restart in {(n_off - steps) * dt_s:g} s "
                                         "(minimum off / restart time)")
        lo, hi = lim.p_min_pu, min(lim.startup_pu, lim.p_max_pu)
        p = min(max(p_ref, lo), hi)
        ps = largest(lo, p, nom, n_on)
        if ps is None or largest(lo, ps, pes, 0) is None:
            return out(0.0, False, True, f"start refused: P_min cannot be held for the minimum "
                                         f"on time at {v0:.3g} m/s")
        return out(ps, True, True, "" if ps >= p - 1e-12 else f"start at {ps:.6g} pu (reserve)")
    lo, hi = max(lim.p_min_pu, p_prev - r), min(lim.p_max_pu, p_prev + r)
    at_sd = p_prev <= lim.shutdown_pu + 1e-9
    if danger:
        return out(0.0, False, True, f"stop in danger ({danger})")
    if not want_on and at_sd and steps >= n_on:
        return out(0.0, False)
    p = min(max(p_ref if want_on else lo, lo), hi)
    why = "" if (abs(p - p_ref) <= 1e-6 or not want_on) else \
        f"reference {p_ref:.6g} pu clipped to [{lo:.6g}, {hi:.6g}]"
    if not want_on:
        why = (f"stop deferred: ramping down to {lo:.6g} pu first (stop allowed from "
               f"{lim.shutdown_pu:.4g} pu after {n_on * dt_s:g} s on)")
    if want_on and p > lo:
        n_down = int(math.ceil(max(p - lim.shutdown_pu, 0.0) / r - 1e-12)) + 1
        ps = largest(lo, p, nom, max(n_down + n_off, n_on - steps))
        if ps is not None and ps < p - 1e-12:
            p, why = ps, f"bridge: lowered to {ps:.6g} pu to stay on through the forecast lull"
    ps = largest(lo, p, pes, 0)
    if ps is not None:
        if ps < p - 1e-12:
            why = (f"ramp-down reserve: from {p:.6g} pu a descent at the ramp limit would pull "
                   f"the rotor below omega_B; lowered to {ps:.6g} pu")
        return out(ps, True, True, why)
    if _one_step_ok(params, w0, v0, lo, dt_s):
        return out(lo, True, True, f"reserve exhausted: descending at the limit to {lo:.6g} pu")
    if at_sd:
        return out(0.0, False, True, f"forced stop from {p_prev:.4g} pu: the rotor cannot carry "
                                     f"P_min at {v0:.3g} m/s ({steps * dt_s:g} s on)")
    return out(0.0, False, False,
               f"infeasible instant: the ramp-down limit needs >= {lo:.4g} pu but the rotor "
               f"cannot carry it at {w0:.4f} pu speed, {v0:.3g} m/s: electrolyzer tripped")
