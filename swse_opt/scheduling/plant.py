"""The scheduling-time-scale plant: rotor speed, pitch curtailment and the electrolyzer power.

On the scheduling time scale (seconds to minutes) the electrical dynamics are settled and the
plant reduces to the one-mass rotor of :mod:`swse_opt.components.rotor` (power form, pu of
``P_base``)::

    M omega domega/dt = p_aero(omega, v, beta) - p_dfig - f omega^2

with ``M = J omega_b^2 / P_base`` (s) and ``f = F omega_b^2 / P_base`` (pu). ``p_dfig`` is the
power the DFIG draws from the **shaft**: its terminal power plus its own and the B2B
converter's losses (:func:`swse_opt.components.component_losses.generator_losses_w`, 1.2 % of rated
at 0.48 pu, 2.8 % at 1 pu), the ``T_e omega = P_dfig + P_gen`` of the simulators' torque
balance and the steady solver. It is ``p_dfig = dfig_power_for_ael_pu(p_ael)`` while the
electrolyzer is on, else 0, with the loss quadratic of :func:`planning_params`: shaft power to
stack power, fitted (:func:`planning_losses`) to the generator losses along the tracking curve
(the speed the plant runs at for that power) and the chain losses at the bus voltage the
schedulers run at (the E-mode droop's target), the IPBC winding conduction included
(:func:`swse_opt.components.chain_losses.operating_chain_loss_pu`). The planning cap on ``p_dfig``
is the shaft power at the DFIG's tracking maximum (:func:`planning_dfig_cap_pu`), so that a
plan at the cap is what the closed loop's terminal cap delivers. Every scheduling entry point
(the schedulers, this plant, the problem builder, the bound, the offline optimum) plans with
these losses. Off the tracking curve (a rotor held at ``omega_C`` by the pitch, or storing
kinetic energy) the generator losses at a given power differ from the fitted ones by the
slip dependence of the rotor current (measured in ``tests/test_scheduling_generator_losses.py``).
The rotor functions (:func:`rotor_dynamics`, :func:`curtail_pitch`, the kinetic energies) are
defined in :mod:`swse_opt.components.rotor` and re-exported here.

Speed limits are ``omega_B <= omega <= omega_C`` (``turbine.omega_B``/``omega_C``). The pitch
loop of the turbine is fast compared with the scheduler step (10 deg/s, tau = 10 ms): in this
plant it holds the speed at ``omega_C`` exactly with the steady pitch of :func:`curtail_pitch`
(the energy it sheds is *curtailed*), held for the rest of the step. The pitch *rate* is
enforced: from one step to the next the pitch moves at most ``pitch_rate_max dt``; when the
holding pitch lies further away the pitch stops at that reach, and where the speed then
rises above ``omega_C`` the step is reported (``pitch_rate_ok = False``). Below ``omega_B`` the plant keeps
integrating and reports the balance violation.

Kinetic energy ``E = 1/2 J (omega omega_b)^2`` (J), or ``K = E / P_base = 1/2 M omega^2`` (pu s):
the storage the schedulers may use.
"""

from __future__ import annotations

import dataclasses
import weakref
from dataclasses import dataclass

import numpy as np

from ..components import turbine as wt
from ..components.chain_losses import _FIT_GRID, dfig_power_for_ael_pu, operating_chain_loss_pu
from ..components.component_losses import generator_loss_pu, tracking_speed_pu
from ..components.rotor import (
    OMEGA_FLOOR_PU,
    RotorConstants,
    curtail_pitch,
    kinetic_energy_J,
    kinetic_energy_pu_s,
    net_aero_pu,
    omega_from_ke_pu_s,
    rotor_accel_np,
    rotor_constants,
    rotor_dynamics,
)
from ..integrate import rk4
from ..memo import cached
from ..params import LossParams, SystemParams
from ..steady.droop_line import droop_anchor_pu

__all__ = ["RotorConstants", "rotor_constants", "rotor_dynamics", "rotor_step", "curtail_pitch",
           "net_aero_pu", "kinetic_energy_J", "kinetic_energy_pu_s", "omega_from_ke_pu_s",
           "PlantSample", "SchedulingPlant", "OMEGA_FLOOR_PU", "OMEGA_C_TOL_PU",
           "lead_pitch", "LEAD_PITCH_ITERATIONS", "initial_pitch", "power_pitch",
           "cp_max_over_pitch", "planning_params", "planning_losses", "planning_dfig_cap_pu",
           "shaft_power_pu"]

OMEGA_C_TOL_PU = 1e-6
"""Speed above ``omega_C`` (pu) that counts as passing it: the rotor equation's RK4 sub-steps
are accurate to about 1e-8 pu per step, and 1e-6 pu is 0.02 mrad/s on a 1.5-MW rotor, far
below any protection setting."""

_PLANNING: weakref.WeakValueDictionary = weakref.WeakValueDictionary()


def planning_params(params: SystemParams) -> SystemParams:
    """``params`` with the losses the scheduling model plans with (idempotent).

    ``losses`` replaced by :func:`planning_losses`: shaft power to stack power, i.e. the
    generator losses (DFIG and B2B converter) upstream of the terminals and, downstream, the
    chain losses at the bus voltage the closed loop holds while a scheduler drives it (the
    anchor of the E-mode droop, :func:`~swse_opt.steady.droop_line.droop_anchor_pu`) with the
    IPBC winding conduction, which the set's quadratic, evaluated at 1 pu, leaves out (on
    ``realistic-1p5mw`` 0.19 % of rated at full current plus 0.09 % no-load). The
    ``[losses]`` model and components are kept (the generator losses read them). A set
    returned by this function is returned as it is.
    """
    if _PLANNING.get(id(params)) is params:
        return params
    out = cached(params, "planning_params", _planning_params)
    _PLANNING[id(out)] = out
    return out


def _operating_voltage_pu(params: SystemParams) -> float:
    return float(droop_anchor_pu(params)[1])


def shaft_power_pu(params: SystemParams, p_terminal_pu, omega_pu=None, u_ac_pu=None):
    """Power (pu) the DFIG draws from the shaft to deliver ``p_terminal_pu`` (pu) at its
    terminals: plus its own and the B2B converter's losses
    (:func:`~swse_opt.components.component_losses.generator_loss_pu`).

    Parameters
    ----------
    params : SystemParams
        The plant's set (or its :func:`planning_params`).
    p_terminal_pu : float or array_like
        DFIG terminal power (pu), floored at 0.
    omega_pu : float or array_like, optional
        Generator speed (pu); default: the tracking-curve speed for that power
        (:func:`~swse_opt.components.component_losses.tracking_speed_pu`, clipped to
        ``[omega_B, omega_C]``), the speed the plant runs at for it.
    u_ac_pu : float, optional
        Bus voltage (pu); default: the droop's target, the voltage the schedulers run at.

    Returns
    -------
    float or numpy.ndarray
        Shaft power (pu): the scheduling model's ``p_dfig``.
    """
    p = np.maximum(np.asarray(p_terminal_pu, dtype=float), 0.0)
    w = tracking_speed_pu(params, p) if omega_pu is None else np.asarray(omega_pu, dtype=float)
    u = _operating_voltage_pu(params) if u_ac_pu is None else float(u_ac_pu)
    out = p + np.asarray(generator_loss_pu(params, p, w, u), dtype=float)
    return float(out) if np.ndim(out) == 0 else out


def planning_losses(params: SystemParams) -> LossParams:
    """The loss quadratic of the scheduling model: shaft power -> electrolyzer power.

    Over the DFIG terminal powers ``P`` of the grid :func:`~swse_opt.components.chain_losses.operating_losses`
    fits on (0.05-1 pu) at the tracking-curve
    speed and the droop's bus voltage ``u``: the shaft power ``S = shaft_power_pu(P)`` and the
    loss ``S - a(P)``, where ``a(P) = P - operating_chain_loss_pu(P, u)`` is what reaches the
    stack (chain quadratic with the no-load conductance at ``u`` and the IPBC conduction).
    ``c0, c1, c2 >= 0`` are fitted to it by non-negative least squares in ``S``.
    """
    from scipy.optimize import nnls

    u = _operating_voltage_pu(params)
    P = _FIT_GRID
    S = shaft_power_pu(params, P, u_ac_pu=u)
    y = S - P + operating_chain_loss_pu(params, P, u)
    (c0, c1, c2), _ = nnls(np.vstack([np.ones_like(S), S, S ** 2]).T, y)
    return dataclasses.replace(params.losses, c0=float(c0), c1=float(c1), c2=float(c2))


def planning_dfig_cap_pu(params: SystemParams) -> float:
    """Largest scheduling ``p_dfig`` (shaft power, pu): the shaft power of the DFIG at its
    tracking maximum ``turbine.P_track_max`` (the closed loop's terminal cap)."""
    return shaft_power_pu(params, params.turbine.P_track_max)


def _planning_params(params: SystemParams) -> SystemParams:
    return params.replace(losses=planning_losses(params))


def rotor_step(params: SystemParams, omega_pu: float, v_mps: float, beta_deg: float,
               p_dfig_pu: float, dt_s: float, n_sub: int = 4) -> float:
    """Rotor speed after ``dt_s`` with wind, pitch and DFIG power held (classical RK4).

    Parameters
    ----------
    omega_pu : float
        Initial speed (pu).
    v_mps : float
        Wind speed (m/s), held over the step.
    beta_deg : float
        Pitch (deg), held.
    p_dfig_pu : float
        DFIG electrical power (pu), held.
    dt_s : float
        Step (s).
    n_sub : int
        RK4 substeps.

    Returns
    -------
    float
        Speed (pu) at the end of the step (no speed limits applied; floored at 0.05 pu).
    """
    return rk4(lambda w: rotor_accel_np(params, w, v_mps, beta_deg, p_dfig_pu),
               float(omega_pu), dt_s / n_sub, n_sub,
               after=lambda w: max(w, OMEGA_FLOOR_PU))[-1]


@dataclass(frozen=True)
class PlantSample:
    """State of the scheduling plant after one step.

    Attributes
    ----------
    omega_pu : float
        Speed at the end of the step (pu).
    beta_deg : float
        Pitch at the end of the step (deg).
    p_dfig_pu : float
        DFIG power over the step (pu).
    curtailed_pu_s : float
        Energy shed by the pitch over the step (pu s).
    pitch_rate_ok : bool
        False when the speed passed ``omega_C`` (by more than :data:`OMEGA_C_TOL_PU`) at a
        sub-step because the pitch rate limit ``turbine.pitch_rate_max`` kept the pitch from
        the angle that holds it; the plant never moves the pitch faster than the limit. (The
        pitch at its reach, short of the steady holding angle, can keep the speed below
        ``omega_C``: that step is no violation.)
    """

    omega_pu: float
    beta_deg: float
    p_dfig_pu: float
    curtailed_pu_s: float
    pitch_rate_ok: bool


def _pitch_table(params: SystemParams):
    lam = np.linspace(0.0, 30.0, 3001)
    beta = np.linspace(max(params.turbine.pitch_min, 0.0), 10.0, 201)
    cp = wt.cp(np.maximum(lam, 0.05)[:, None], beta[None, :], params.turbine.cp)
    j = np.argmax(cp, axis=1)
    return lam, beta[j], cp[np.arange(lam.size), j]


def power_pitch(params: SystemParams, omega_pu, v_mps):
    """Pitch (deg) that maximises the aerodynamic power at the present tip-speed ratio.

    With the generic Cp the fine pitch is the best only near the optimal tip-speed ratio: above
    it (a rotor held at omega_B in a lull, or running fast in light wind) 1-2 deg of pitch
    raise Cp (at lambda = 11.4, omega_B at 5 m/s: 0.436 at 1.5 deg against 0.312 at 0 deg).
    Tabulated once per parameter set over lambda in [0, 30] (0.01 steps, pitch 0-10 deg in
    0.05 deg steps); the schedulers request it as their minimum pitch.
    """
    lam, b, _ = cached(params, "power_pitch", _pitch_table, on=(params.turbine,))
    c = rotor_constants(params)
    x = c.lam_per_omega_v * np.asarray(omega_pu, dtype=float) / np.maximum(v_mps, wt.V_MIN)
    out = np.interp(x, lam, b)
    return float(out) if np.ndim(out) == 0 else out


def cp_max_over_pitch(params: SystemParams, lam):
    """Largest Cp (-) over the pitch at tip-speed ratio ``lam`` (the table of
    :func:`power_pitch`)."""
    lt, _, cp = cached(params, "power_pitch", _pitch_table, on=(params.turbine,))
    return np.interp(np.asarray(lam, dtype=float), lt, cp)


def initial_pitch(params: SystemParams, omega_pu: float, v_mps: float, p_dfig_pu: float = 0.0
                  ) -> float:
    """Steady pitch (deg) of a rotor at ``omega_pu`` in wind ``v_mps`` with the DFIG at
    ``p_dfig_pu``: the holding pitch at ``omega_C`` (0 below it)."""
    c = rotor_constants(params)
    if omega_pu < c.omega_max - 1e-9:
        return 0.0
    return float(curtail_pitch(params, c.omega_max, v_mps, p_dfig_pu))


class SchedulingPlant:
    """Rotor + pitch + electrolyzer power on the scheduler's step (wind held over each step).

    Parameters
    ----------
    params : SystemParams
    dt_s : float
        Step (s).
    omega0_pu : float
        Initial speed (pu).
    n_sub : int
        RK4 substeps per step.
    beta0_deg : float
        Pitch at the start (deg), where the rate limit counts from; :func:`initial_pitch` gives
        the steady pitch of a rotor starting at ``omega_C``.
    """

    def __init__(self, params: SystemParams, dt_s: float, omega0_pu: float, n_sub: int = 4,
                 beta0_deg: float = 0.0):
        self.params = planning_params(params)
        self.dt_s = float(dt_s)
        self.n_sub = int(n_sub)
        self.omega_pu = float(omega0_pu)
        self.beta_deg = float(beta0_deg)

    def step(self, p_ael_pu: float, ael_on: bool, v_mps: float, beta_ref_deg: float = 0.0
             ) -> PlantSample:
        """Advance one step with the electrolyzer at ``p_ael_pu`` (pu) and wind ``v_mps`` (m/s).

        ``beta_ref_deg`` is a minimum pitch (explicit curtailment request, deg); the speed limit
        ``omega_C`` is held by the pitch on top of it.
        """
        p = self.params
        c = rotor_constants(p)
        p_dfig = float(dfig_power_for_ael_pu(p_ael_pu, p.losses)) if ael_on else 0.0
        # the pitch moves at most pitch_rate_max dt from where the last step left it
        reach = p.turbine.pitch_rate_max * self.dt_s
        b_lo = max(self.beta_deg - reach, p.turbine.pitch_min, 0.0)
        b_hi = min(self.beta_deg + reach, p.turbine.pitch_max)
        beta_base = min(max(float(beta_ref_deg), b_lo), max(b_hi, b_lo))
        h = self.dt_s / self.n_sub
        w, beta_hold, curtailed, rate_ok = self.omega_pu, None, 0.0, True
        limited = False       # the holding pitch lies beyond this step's reach
        beta_used = beta_base
        for _ in range(self.n_sub):
            beta = beta_base if beta_hold is None else beta_hold
            w_new = rotor_step(p, w, v_mps, beta, p_dfig, h, n_sub=1)
            if w_new > c.omega_max and beta_hold is None:
                need = max(curtail_pitch(p, c.omega_max, v_mps, p_dfig), beta_base)
                beta_hold = min(need, b_hi)
                limited = need > b_hi + 1e-9
                if limited:       # the pitch stops at its reach: the speed may pass omega_C
                    w_new = rotor_step(p, w, v_mps, beta_hold, p_dfig, h, n_sub=1)
            if w_new > c.omega_max and not limited:
                # pitch holds omega_C: energy above it is shed
                curtailed += max(kinetic_energy_pu_s(p, w_new, c.omega_max), 0.0)
                w_new = c.omega_max
            elif w_new > c.omega_max + OMEGA_C_TOL_PU:
                # a violation only where the speed does pass omega_C: the pitch at its reach
                # (short of the steady holding angle) may still keep it below
                rate_ok = False
            beta_used = beta if beta_hold is None else beta_hold
            w = w_new
        # pitch energy with the base pitch (explicit requests)
        if beta_base > 0.0:
            curtailed += h * self.n_sub * max(
                net_aero_pu(p, w, v_mps, 0.0) - net_aero_pu(p, w, v_mps, beta_base), 0.0)
        self.omega_pu, self.beta_deg = w, beta_used
        return PlantSample(w, beta_used, p_dfig, curtailed, rate_ok)


LEAD_PITCH_ITERATIONS = 12
"""Bisection steps of :func:`lead_pitch`: the request is found to ``reach / 2^12`` (0.002 deg
at 10 deg/s and 1-s steps), far below what changes the speed measurably."""


def lead_pitch(params: SystemParams, dt_s: float, omega_pu: float, beta_now_deg: float,
               p_ael_pu: float, ael_on: bool, v_now_mps: float, v_next_mps: float,
               beta_req_deg: float, n_sub: int = 4) -> float:
    """Smallest pitch request (deg, at least ``beta_req_deg``) for the coming step after which
    the pitch, moving at its rate limit, can still hold the speed at ``omega_C`` in the step
    after it.

    The plant (:class:`SchedulingPlant`) pitches only once the speed reaches ``omega_C``, and
    by at most ``pitch_rate_max dt`` a step: where the wind of the next step jumps or the
    rotor is accelerating into ``omega_C``, the holding pitch lies beyond that reach and the
    speed passes ``omega_C`` (a pitch-rate violation) although the pitch could have been
    started a step earlier. A request is accepted when this step at the request (power
    ``p_ael_pu``, wind ``v_now_mps``) and the next one (the same power held, wind
    ``v_next_mps``, the pitch requested at the most it can reach) both keep the speed at or
    below ``omega_C`` (``pitch_rate_ok``); the smallest accepted request is found by
    bisection (:data:`LEAD_PITCH_ITERATIONS`) up to the pitch reachable this step, which is
    returned when even it is not accepted (the most that can be done). Gate: when the rotor
    stays below ``omega_C`` over both steps at the requested pitch with the DFIG at the
    power, nothing is simulated further.

    Parameters
    ----------
    params : SystemParams
    dt_s : float
        Step (s).
    omega_pu, beta_now_deg : float
        Speed (pu) and pitch (deg) at the start of the coming step.
    p_ael_pu : float
        Electrolyzer power of the coming step (pu), held for the next one.
    ael_on : bool
    v_now_mps, v_next_mps : float
        Wind of the coming step and of the one after it (m/s).
    beta_req_deg : float
        The scheduler's pitch request (its minimum pitch, deg).
    n_sub : int
        RK4 sub-steps of the plant.

    Returns
    -------
    float
        Pitch request (deg), ``>= beta_req_deg``.
    """
    c = rotor_constants(params)
    t = params.turbine
    reach = t.pitch_rate_max * dt_s
    d = float(dfig_power_for_ael_pu(p_ael_pu, params.losses)) if ael_on else 0.0
    b_lo = max(beta_now_deg - reach, t.pitch_min, 0.0)
    w1 = rotor_step(params, omega_pu, v_now_mps, max(beta_req_deg, b_lo), d, dt_s, n_sub)
    w2 = rotor_step(params, w1, v_next_mps, 0.0, d, dt_s, n_sub)
    if max(w1, w2) < c.omega_max - 1e-6:      # monotone within a step: the ends suffice
        return float(beta_req_deg)

    def ok(b):
        pl = SchedulingPlant(params, dt_s, omega_pu, n_sub=n_sub, beta0_deg=beta_now_deg)
        if not pl.step(p_ael_pu, ael_on, v_now_mps, b).pitch_rate_ok:
            return False
        return pl.step(p_ael_pu, ael_on, v_next_mps, pl.beta_deg + reach).pitch_rate_ok

    lo = float(beta_req_deg)
    if ok(lo):
        return lo
    hi = min(beta_now_deg + reach, t.pitch_max)
    if hi <= lo or not ok(hi):
        return max(lo, hi)
    for _ in range(LEAD_PITCH_ITERATIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi
