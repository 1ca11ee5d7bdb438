"""Safety projection of a scheduler's power reference onto the electrolyzer and rotor limits.

Every setpoint a :class:`~swse_opt.scheduling.scheduler.Scheduler` returns passes through
:func:`project_setpoint`: ramp, range, start/stop allowances and the rotor's kinetic energy above
omega_B (:func:`balance_limit_pu`, :func:`ramp_down_is_safe`). Powers in pu of ``P_base``.
"""

from __future__ import annotations

import math

import numpy as np

from ..components.losses import ael_power_from_dfig_pu, dfig_power_for_ael_pu
from ..components.rotor import kinetic_energy_pu_s, net_aero_pu, rotor_constants
from ..params import SystemParams
from .problem import Limits, limits_from_params
from .types import PlantState, Projection

__all__ = ["AERO_MARGIN", "balance_limit_pu", "ramp_down_is_safe", "project_setpoint"]


def balance_limit_pu(params: SystemParams, omega_pu: float, v_mps: float, dt_s: float) -> float:
    """Largest electrolyzer power (pu) the rotor can carry for ``dt_s`` without leaving ω_B.

    Energy balance over the step with the wind held: the DFIG may draw the aerodynamic power
    (its smaller value at the present speed and at ``omega_B``, a conservative bound for the
    unimodal Cp) plus the kinetic energy above ``omega_B``: ``d_max = a + (K(ω) - K(ω_B))/dt``.
    """
    c = rotor_constants(params)
    w_lo = c.omega_min * (1.0 + 1e-6)
    a = min(net_aero_pu(params, omega_pu, v_mps), net_aero_pu(params, w_lo, v_mps))
    d_max = a + (kinetic_energy_pu_s(params, omega_pu) - kinetic_energy_pu_s(params, w_lo)) / dt_s
    return float(ael_power_from_dfig_pu(max(d_max, 0.0), params.losses))


AERO_MARGIN = 0.10
"""Fraction of the modelled aerodynamic power :func:`ramp_down_is_safe` does not count on
(turbulence within a step, pitch not at fine, drive-train and generator losses the scheduling
rotor leaves out)."""


def ramp_down_is_safe(params: SystemParams, omega_pu: float, v_mps: float, p_pu: float,
                      ramp_pu_s: float, dt_s: float) -> bool:
    """Whether a ramp-down at the limit from ``p_pu`` keeps the rotor at or above ω_B.

    The one-step :func:`balance_limit_pu` is not enough under a ramp limit: the electrolyzer
    needs ``(p - p*) / r`` steps to come down to the power ``p*`` the rotor carries, and the
    kinetic energy above ω_B must cover the deficit all the way. The descent ``p_j = p - j r``
    is simulated on the scheduling rotor (:mod:`.plant`, the wind held at ``v_mps``, the
    aerodynamic power tabulated over the speed range, the pitch shedding any surplus above
    ω_C) until the DFIG power no longer exceeds the aerodynamic power at the present speed.
    """
    c = rotor_constants(params)
    r = max(float(ramp_pu_s) * dt_s, 1e-12)
    w_grid = np.linspace(0.9 * c.omega_min, c.omega_max, 65)
    a_grid = (1.0 - AERO_MARGIN) * np.asarray(net_aero_pu(params, w_grid, v_mps), dtype=float)
    K_lo = float(kinetic_energy_pu_s(params, c.omega_min))
    K_hi = float(kinetic_energy_pu_s(params, c.omega_max))
    K = min(float(kinetic_energy_pu_s(params, omega_pu)), K_hi)
    steps = int(math.ceil(max(p_pu, 0.0) / r)) + 1
    p_j = np.maximum(p_pu - r * np.arange(steps), 0.0)
    d_j = np.asarray(dfig_power_for_ael_pu(p_j, params.losses), dtype=float)
    d_j[p_j <= 0.0] = 0.0
    for d in d_j:
        a = float(np.interp(math.sqrt(2.0 * K / c.M_s), w_grid, a_grid))
        if d <= a:
            return True
        K = min(K + dt_s * (a - d), K_hi)
        if K < K_lo:
            return False
    return True


def project_setpoint(params: SystemParams, state: PlantState, p_ref: float, dt_s: float,
                     want_on: bool | None = None, limits: Limits | None = None) -> Projection:
    """Project a power reference onto the electrolyzer's ramp, range and on/off rules.

    The feasible set for the next step is, with ``r = ramp dt``:

    * on before (``p_prev > 0``): ``[max(P_min, p_prev - r), min(P_max, p_prev + r, p_bal)]``,
      plus ``0`` if ``p_prev <= SD`` (shut-down allowance, ``limits.shutdown_pu``);
    * off before: ``0`` or ``[P_min, min(SU, P_max, p_bal)]`` (start-up allowance
      ``limits.startup_pu``, the jump 0 -> SU; afterwards eq. (14) applies);

    where ``p_bal`` is :func:`balance_limit_pu` (the rotor may not be pulled below ω_B). The
    reference is clipped into the interval; if a ramp-down at the limit from the result would
    pull the rotor below ω_B (:func:`ramp_down_is_safe`), the electrolyzer descends at the limit
    now (the lower end) -- without that reserve, a plan that holds full power while the rotor
    slows reaches an instant where only a trip is left, which at high wind leaves the rotor
    unloaded and overspeeding; a reference below ``P_min`` asks for "off" when it
    is under ``P_min / 2`` (rounding of the convex relaxation), unless ``want_on`` says. When
    neither the interval nor 0 is allowed (the wind collapsed faster than the electrolyzer may
    ramp down and the kinetic energy is spent) the electrolyzer is tripped: ``p = 0``,
    ``feasible = False``.

    Parameters
    ----------
    params : SystemParams
    state : PlantState
        Measured state (speed, wind, previous power and on/off).
    p_ref : float
        Reference electrolyzer power (pu).
    dt_s : float
        Step (s).
    want_on : bool, optional
        Explicit on/off intent (default: from ``p_ref``).
    limits : Limits, optional
        Precomputed limits (default :func:`limits_from_params` at ``dt_s``).

    Returns
    -------
    Projection
    """
    lim = limits if limits is not None else limits_from_params(params, dt_s)
    p_ref = float(p_ref) if math.isfinite(p_ref) else 0.0
    r = lim.ramp_pu_s * dt_s
    p_prev = float(state.p_ael_pu)
    was_on = bool(state.ael_on) and p_prev > 0.0
    if want_on is None:
        want_on = p_ref >= 0.5 * lim.p_min_pu and p_ref > 0.0
    tol = 1e-12
    p_bal = balance_limit_pu(params, state.omega_pu, state.v_wind_mps, dt_s)
    if was_on:
        lo, hi = max(lim.p_min_pu, p_prev - r), min(lim.p_max_pu, p_prev + r)
        can_off = p_prev <= lim.shutdown_pu + 1e-9
    else:
        lo, hi = lim.p_min_pu, min(lim.startup_pu, lim.p_max_pu)
        can_off = True
    hi_bal = min(hi, p_bal)
    interval = lo <= hi_bal + tol

    def out(p, on, ok=True, why=""):
        return Projection(float(p), bool(on), ok, abs(p - p_ref) > 1e-12 or on != want_on, why)

    if want_on:
        if interval:
            p = min(max(p_ref, lo), max(hi_bal, lo))
            why = ("" if abs(p - p_ref) <= 1e-6 else
                   f"reference {p_ref:.6g} pu clipped to [{lo:.6g}, {hi_bal:.6g}]")
            if was_on and p > lo and not ramp_down_is_safe(
                    params, state.omega_pu, state.v_wind_mps, p, lim.ramp_pu_s, dt_s):
                why = (f"ramp-down reserve: from {p:.6g} pu a descent at the ramp limit would "
                       f"pull the rotor below omega_B at {state.v_wind_mps:.3g} m/s; "
                       f"descending at the limit to {lo:.6g} pu")
                p = lo
            return out(p, True, True, why)
        if can_off:
            return out(0.0, False, True, f"cannot run: the rotor carries at most {p_bal:.4g} pu, "
                       f"below {lo:.4g} pu")
    else:
        if can_off:
            return out(0.0, False)
        if interval:
            return out(lo, True, True, f"stop deferred: ramping down to {lo:.6g} pu first "
                       f"(stop allowed from {lim.shutdown_pu:.4g} pu)")
    return out(0.0, False, False,
               f"infeasible instant: the ramp-down limit needs >= {lo:.4g} pu but the rotor "
               f"carries at most {p_bal:.4g} pu at {state.omega_pu:.4f} pu speed, "
               f"{state.v_wind_mps:.3g} m/s: electrolyzer tripped")
