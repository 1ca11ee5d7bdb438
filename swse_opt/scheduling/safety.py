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
integration error on the scheduling plant (:data:`RESERVE_MARGIN`) and, in the closed loop, the
turbulence within a step that the held wind leaves out (:data:`RESERVE_MARGIN_LOOP`).

The check integrates the kinetic energy ``K`` (pu s) with forward Euler on sub-steps and the
net aerodynamic power interpolated linearly on a speed grid (concave between grid points:
linear interpolation under-estimates it, a conservative error).
"""

from __future__ import annotations

import math

import numpy as np

from ..components import turbine as wt
from ..components.losses import dfig_power_for_ael_pu
from ..components.rotor import rotor_constants
from ..params import SystemParams
from .plant import cp_max_over_pitch
from .problem import Limits

__all__ = ["RESERVE_MARGIN", "RESERVE_MARGIN_LOOP", "RESERVE_Z", "ReserveBand", "descent_is_safe", "largest_safe_power",
           "descent_powers"]

RESERVE_MARGIN = 0.02
"""Fraction of the modelled aerodynamic power the reserve does not count on, on the scheduling
plant (whose rotor *is* the model, wind held over each step): it covers only the check's own
Euler sub-steps and linear interpolation (a hypothesis test checks every descent called safe on
the RK4 rotor)."""

RESERVE_MARGIN_LOOP = 0.09
"""The margin in the closed loop (:func:`~.in_the_loop.run_in_the_loop`), derived from the
turbulence within a step (:func:`swse_opt.studies.reserve_margin.within_step_deficit`): the
held sample over-states the power of the true wind within the step by up to 36 % in single
steps (99 % quantile, class A, 8-12 m/s), and the 99 % quantile of its mean over 10 steps (the
length of a descent from half load) is 6.2-9.3 % on the README's winds; 0.09 covers that."""

RESERVE_Z = 3.0
"""Default multiple of the measured wind-drop spread (:class:`ReserveBand`) the reserve
subtracts from an imperfect forecast (persistence, noisy)."""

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


def _aero_rows(params: SystemParams, winds, n: int, margin: float):
    """Net aerodynamic power less the margin on the speed grid, per distinct wind of the first
    ``n`` steps (last value held): ``(rows, index per step, grid start, grid step)``."""
    c = rotor_constants(params)
    w = np.asarray(winds, dtype=float).ravel()
    wj = w[np.minimum(np.arange(n), max(w.size - 1, 0))] if w.size else np.zeros(n)
    w_lo, w_hi = 0.9 * c.omega_min, c.omega_max
    wg = np.linspace(w_lo, w_hi, _GRID)
    uniq, inv = np.unique(wj, return_inverse=True)
    # the schedulers request the power-maximising pitch (plant.power_pitch): Cp at its best
    vv = np.maximum(uniq, wt.V_MIN)[:, None]
    cp = cp_max_over_pitch(params, c.lam_per_omega_v * wg[None, :] / vv)
    a_u = c.aero_k * uniq[:, None] ** 3 * cp - c.f_pu * wg[None, :] ** 2
    a_u = a_u - margin * np.maximum(a_u, 0.0)
    return a_u.tolist(), inv.tolist(), w_lo, (w_hi - w_lo) / (_GRID - 1)


def _checker(params: SystemParams, omega_pu: float, winds, lim: Limits, hold_steps: int,
             margin: float, p_max: float):
    """``ok(p)`` for every candidate up to ``p_max``, sharing one aerodynamic table."""
    c = rotor_constants(params)
    n = descent_powers(max(p_max, lim.p_min_pu), lim, hold_steps).size
    rows, inv, w_lo, dw = _aero_rows(params, winds, n, margin)

    def ok(p):
        if p <= 0.0:
            return True
        pj = descent_powers(p, lim, hold_steps)
        dj = np.asarray(dfig_power_for_ael_pu(pj, params.losses), dtype=float).tolist()
        return _simulate(c.M_s, omega_pu, c.omega_min, c.omega_max, w_lo, dw, rows, inv, dj,
                         lim.dt_s)
    return ok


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
    return _checker(params, omega_pu, winds, lim, hold_steps, margin, p_pu)(p_pu)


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
    ok = _checker(params, omega_pu, winds, lim, hold_steps, margin, hi)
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
