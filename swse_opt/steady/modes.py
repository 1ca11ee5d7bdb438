"""Mode boundaries of eqs. (8)-(10) and the closed-form schedule of eq. (16).

The paper states eqs. (9)-(10) and (16) with ``P_AEL = P_W`` (eq. 12, lossless). Here the MPPT
power is compared on the electrolyzer side, ``P_avail = P_W^MPPT - P_loss(P_W^MPPT)``, so that
"the AEL is full" means the electrolyzer really is at its rating; with zero losses the two agree.
All powers in pu of the system base, rates in pu/s.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..components.chain_losses import ael_power_from_dfig_pu, dfig_power_for_ael_pu
from ..params import SystemParams

__all__ = ["ramp_limit_pu_s", "ael_limits_pu", "mode_flags", "mode_conditions",
           "n_mode_allowed", "n_mode_cap_pu", "eq16_setpoint", "CONDITIONS"]

CONDITIONS = ("below_min", "above_rated", "ramp")


def ramp_limit_pu_s(p: SystemParams, delta_wind_pu_s: float = float("inf")) -> float:
    """``min{delta_AEL, delta_wind}`` of eq. (8) in pu/s (delta_AEL = ramp x P_AEL^rated)."""
    d_ael = p.electrolyzer.ramp_frac_per_s * p.electrolyzer.P_rated / p.P_base
    return min(d_ael, delta_wind_pu_s)


def ael_limits_pu(p: SystemParams) -> tuple[float, float]:
    """``(P_AEL^min, P_AEL^rated)`` in pu of the system base."""
    rated = p.electrolyzer.P_rated / p.P_base
    return p.electrolyzer.P_min_frac * rated, rated


def _fabs(x):
    return ca.fabs(x) if isinstance(x, (ca.SX, ca.MX)) else abs(x)


def n_mode_cap_pu(p: SystemParams) -> float | None:
    """The most DFIG power (pu) N-mode may ask for: what the stack absorbs at its rating.

    ``dfig_power_for_ael_pu(P_AEL^rated)``, the DFIG power at which the eq. (10) test
    ``above_rated`` (:func:`mode_flags`) turns true: the boundary at which the central controller
    switches N -> E, so the cap binds exactly while that switch is due (during the minimum dwell
    after an E -> N change, or within the sample in which the MPPT power crosses it). E -> N
    needs the MPPT power below the same boundary less the hysteresis, so a return to N-mode
    starts below the cap. In N-mode the IPBC holds the DC node with a duty capped at the
    stack's rating; a DFIG asked for more would charge the node (the bus rises to the
    overvoltage trip in under a second). The closed loop also loses the IPBC's conduction
    (:func:`~swse_opt.components.chain_losses.operating_chain_loss_pu`), so at the cap the stack
    takes a little less than its rating and the voltage PI keeps its authority.

    Parameters
    ----------
    p : SystemParams
        The set (its electrolyzer rating, chain-loss quadratic and tracking maximum).

    Returns
    -------
    float or None
        The cap (pu of the system base), or None when it is at or above the tracking curve's
        maximum ``turbine.P_track_max``: the stack absorbs all the turbine can deliver
        (electrolyzer/turbine ratio 1) and the cap would never bind.
    """
    p_rated = ael_limits_pu(p)[1]
    cap = float(dfig_power_for_ael_pu(p_rated, p.losses))
    if not np.isfinite(cap) or cap >= p.turbine.P_track_max:
        return None
    return cap


def mode_flags(p_mppt_pu, p: SystemParams, dp_dt_pu_s=0.0, ramp_on=1.0, margin_pu=0.0):
    """The three eq. (10) tests as truth values (bools for numbers, 0/1 expressions for CasADi).

    Returns
    -------
    (below_min, above_rated, ramp)
    """
    p_min, p_rated = ael_limits_pu(p)
    p_avail = ael_power_from_dfig_pu(p_mppt_pu, p.losses)
    tol = 1.0 + p.supervisor.ramp_tolerance
    ramp = _fabs(dp_dt_pu_s) > tol * ramp_limit_pu_s(p)
    return p_avail < p_min + margin_pu, p_avail > p_rated - margin_pu, ramp_on * ramp


def mode_conditions(p_mppt_pu: float, p: SystemParams, dp_dt_pu_s: float = 0.0,
                    ramp_limited: bool = True, margin_pu: float = 0.0) -> tuple[str, ...]:
    """The eq. (10) E-mode conditions that hold (empty tuple: N-mode allowed, eqs. 8-9).

    Parameters
    ----------
    p_mppt_pu : float
        MPPT (DFIG-side) power, pu.
    dp_dt_pu_s : float
        Measured rate of the DFIG power, pu/s (eq. 8).
    ramp_limited : bool
        Whether the ramp constraint is active (paper cases 2 vs 1).
    margin_pu : float
        Hysteresis: the power tests are tightened by this margin (pu).

    Returns
    -------
    tuple of str
        Any of ``"below_min"``, ``"above_rated"``, ``"ramp"``.
    """
    flags = mode_flags(float(p_mppt_pu), p, float(dp_dt_pu_s), 1.0 if ramp_limited else 0.0,
                       margin_pu)
    return tuple(n for n, f in zip(CONDITIONS, flags, strict=True) if bool(f))


def n_mode_allowed(p_mppt_pu: float, p: SystemParams, dp_dt_pu_s: float = 0.0,
                   ramp_limited: bool = True) -> bool:
    """True when eqs. (8) and (9) both hold (paper Fig. 8)."""
    return not mode_conditions(p_mppt_pu, p, dp_dt_pu_s, ramp_limited)


def eq16_setpoint(p_avail_pu, p_prev_pu, dt_s: float, p: SystemParams,
                  delta_wind_pu_s: float = float("inf")):
    """The paper's closed-form optimum, eq. (16), literally (a forward pass).

    ``P(t) = min{P_avail, P_rated, P(t - dt) + min(delta_AEL, delta_wind) dt}`` if
    ``P_avail >= P_min`` else 0. Note that it bounds only the ramp *up*: it follows a falling
    ``P_avail`` down at any rate (see :class:`swse_opt.scheduling.GreedyScheduler`).

    Parameters
    ----------
    p_avail_pu : float or array
        Power available to the electrolyzer (pu).
    p_prev_pu : float or array
        Previous setpoint (pu).
    dt_s : float
        Step (s).
    """
    p_min, p_rated = ael_limits_pu(p)
    rc = p_prev_pu + ramp_limit_pu_s(p, delta_wind_pu_s) * dt_s
    val = np.minimum(np.minimum(p_avail_pu, p_rated), rc)
    return np.where(np.asarray(p_avail_pu) >= p_min, val, 0.0)
