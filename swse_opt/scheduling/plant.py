"""The scheduling-time-scale plant: rotor speed, pitch curtailment and the electrolyzer power.

On the scheduling time scale (seconds to minutes) the electrical dynamics are settled and the
plant reduces to the one-mass rotor, referred to the generator (high-speed) shaft::

    J omega_b^2 omega domega/dt = P_aero(omega, v, beta) - P_dfig - F omega_b^2 omega^2

with ``omega`` in pu of the synchronous speed ``omega_b = p.base.omega_m`` (rad/s per pu),
``J = J_turbine + J_gen`` (kg m^2, HSS) and ``F`` the viscous friction (N m s/rad). Divided by the
power base ``P_base`` (W) it reads ``M omega domega/dt = p_aero - p_dfig - f omega^2`` with
``M = J omega_b^2 / P_base`` (s) and ``f = F omega_b^2 / P_base`` (pu). The DFIG delivers
``p_dfig = dfig_power_for_ael_pu(p_ael)`` while the electrolyzer is on, else 0.

Speed limits are ``omega_B <= omega <= omega_C`` (``turbine.omega_B``/``omega_C``). The pitch
loop of the turbine is fast compared with the scheduler step (10 deg/s, tau = 10 ms): in this
plant it holds the speed at ``omega_C`` exactly with the steady pitch of :func:`curtail_pitch`
(the energy it sheds is *curtailed*); the pitch *rate* this needs is checked and reported by
:class:`SchedulingPlant` (``pitch_rate_ok``), not enforced. Below ``omega_B`` the plant keeps
integrating and reports the balance violation.

Kinetic energy ``E = 1/2 J (omega omega_b)^2`` (J), or ``K = E / P_base = 1/2 M omega^2`` (pu s):
the storage the schedulers may use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from ..components import turbine as wt
from ..components.losses import dfig_power_for_ael_pu
from ..params import SystemParams

__all__ = ["RotorConstants", "rotor_constants", "rotor_dynamics", "rotor_step", "curtail_pitch",
           "net_aero_pu", "kinetic_energy_J", "kinetic_energy_pu_s", "omega_from_ke_pu_s",
           "PlantSample", "SchedulingPlant", "OMEGA_FLOOR_PU"]

OMEGA_FLOOR_PU = 0.05
"""Numerical floor of the integrated speed (pu): guards the division by omega."""


@dataclass(frozen=True)
class RotorConstants:
    """Constants of the scheduling rotor model, all derived from a parameter set.

    Attributes
    ----------
    M_s : float
        ``J omega_b^2 / P_base`` (s): ``K = 1/2 M omega^2`` is the kinetic energy in pu s.
    f_pu : float
        Friction coefficient ``F omega_b^2 / P_base`` (pu at 1 pu speed).
    omega_b : float
        Speed base (rad/s per pu).
    omega_min, omega_max : float
        Speed limits ``turbine.omega_B``, ``turbine.omega_C`` (pu).
    lam_per_omega_v : float
        ``lambda = lam_per_omega_v * omega_pu / v`` (tip-speed ratio factor, m/s per pu).
    aero_k : float
        ``P_aero / P_base = aero_k v^3 Cp`` (pu s^3/m^3).
    """

    M_s: float
    f_pu: float
    omega_b: float
    omega_min: float
    omega_max: float
    lam_per_omega_v: float
    aero_k: float


_CACHE: dict[tuple[int, str], tuple[object, object]] = {}


def cached(params: SystemParams, key: str, factory, on: tuple | None = None):
    """``factory(params)``, memoised per parameter-set *object* (identity, not equality).

    Hashing a SystemParams hashes every field, which is slower than the models it would save,
    so the cache is keyed by ``id`` and guarded by an identity check. ``on``: the sub-objects
    the value depends on (e.g. ``(params.turbine, params.drivetrain)``), so that a copy made by
    ``params.replace(electrolyzer__...)`` shares it.
    """
    objs = (params,) if on is None else tuple(on)
    k = (tuple(id(o) for o in objs), key)
    hit = _CACHE.get(k)
    if hit is not None and all(a is b for a, b in zip(hit[0], objs, strict=True)):
        return hit[1]
    if len(_CACHE) > 256:
        _CACHE.clear()
    value = factory(params)
    _CACHE[k] = (objs, value)
    return value


def rotor_constants(params: SystemParams) -> RotorConstants:
    """Constants of the scheduling rotor model (cached per parameter set)."""
    return cached(params, "rotor", _rotor_constants)


def _rotor_constants(params: SystemParams) -> RotorConstants:
    t, d = params.turbine, params.drivetrain
    wb = params.base.omega_m
    J = d.J_turbine + d.J_gen
    return RotorConstants(M_s=J * wb ** 2 / params.P_base, f_pu=d.F_friction * wb ** 2 / params.P_base,
                          omega_b=wb, omega_min=t.omega_B, omega_max=t.omega_C,
                          lam_per_omega_v=wb / t.gear_ratio * t.R,
                          aero_k=0.5 * t.rho * math.pi * t.R ** 2 / params.P_base)


def net_aero_pu(params: SystemParams, omega_pu, v_mps, beta_deg=0.0):
    """Aerodynamic power less friction, ``p_aero - f omega^2`` (pu of P_base), numpy.

    Same formula as :func:`swse_opt.components.turbine.aero_power` (divided by ``P_base``) with
    the constants cached; accepts scalars or arrays.
    """
    c = rotor_constants(params)
    v = np.asarray(v_mps, dtype=float)
    lam = c.lam_per_omega_v * np.asarray(omega_pu, dtype=float) / np.maximum(v, wt.V_MIN)
    p = c.aero_k * v ** 3 * wt.cp(lam, beta_deg, params.turbine.cp)
    out = p - c.f_pu * np.asarray(omega_pu, dtype=float) ** 2
    return float(out) if np.ndim(out) == 0 else out


def rotor_dynamics(params: SystemParams) -> ca.Function:
    """The rotor equation as a CasADi SX Function.

    Returns
    -------
    casadi.Function
        ``rotor(omega, v, beta, p_dfig_pu) -> domega_dt``: speed (pu), wind (m/s), pitch (deg),
        DFIG power (pu); output dω/dt (pu/s) from
        ``J omega_b^2 omega domega/dt = P_aero - P_dfig - F omega_b^2 omega^2``.
    """
    c = rotor_constants(params)
    w, v, b, pd = (ca.SX.sym(n) for n in ("omega", "v", "beta", "p_dfig_pu"))
    p_aero = wt.aero_power(w, v, b, params) / params.P_base
    dw = (p_aero - pd - c.f_pu * w ** 2) / (c.M_s * ca.fmax(w, OMEGA_FLOOR_PU))
    return ca.Function("rotor", [w, v, b, pd], [dw], ["omega", "v", "beta", "p_dfig_pu"],
                       ["domega_dt"])


def _domega(params, c, w, v, beta, p_dfig):
    return (net_aero_pu(params, w, v, beta) - p_dfig) / (c.M_s * max(w, OMEGA_FLOOR_PU))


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
    c = rotor_constants(params)
    h = dt_s / n_sub
    w = float(omega_pu)
    for _ in range(n_sub):
        k1 = _domega(params, c, w, v_mps, beta_deg, p_dfig_pu)
        k2 = _domega(params, c, w + 0.5 * h * k1, v_mps, beta_deg, p_dfig_pu)
        k3 = _domega(params, c, w + 0.5 * h * k2, v_mps, beta_deg, p_dfig_pu)
        k4 = _domega(params, c, w + h * k3, v_mps, beta_deg, p_dfig_pu)
        w = max(w + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), OMEGA_FLOOR_PU)
    return w


def curtail_pitch(params: SystemParams, omega_pu: float, v_mps: float, p_demand_pu: float) -> float:
    """Pitch that holds the rotor at ``omega_pu`` while the DFIG draws ``p_demand_pu``.

    Parameters
    ----------
    omega_pu : float
        Speed to hold (pu), normally the limit ``omega_C``.
    v_mps : float
        Wind speed (m/s).
    p_demand_pu : float
        DFIG power (pu of P_base).

    Returns
    -------
    float
        Pitch (deg): 0 when the wind at fine pitch does not exceed the demand (no curtailment
        needed), ``pitch_max`` when even that cannot shed enough, else the root of
        ``p_aero(omega, v, beta) - f omega^2 = p_demand``.
    """
    t = params.turbine
    lo = max(t.pitch_min, 0.0)

    def g(b):
        return net_aero_pu(params, omega_pu, v_mps, b) - p_demand_pu

    if g(lo) <= 0.0:
        return lo
    if g(t.pitch_max) >= 0.0:
        return t.pitch_max
    return brentq(g, lo, t.pitch_max, xtol=1e-9)


def kinetic_energy_J(params: SystemParams, omega_pu):
    """Rotor kinetic energy ``1/2 J (omega omega_b)^2`` (J), J = J_turbine + J_gen (HSS)."""
    d = params.drivetrain
    return 0.5 * (d.J_turbine + d.J_gen) * (np.asarray(omega_pu) * params.base.omega_m) ** 2


def kinetic_energy_pu_s(params: SystemParams, omega_pu):
    """Rotor kinetic energy over the power base, ``1/2 M omega^2`` (pu s)."""
    return 0.5 * rotor_constants(params).M_s * np.asarray(omega_pu, dtype=float) ** 2


def omega_from_ke_pu_s(params: SystemParams, K_pu_s):
    """Inverse of :func:`kinetic_energy_pu_s`: speed (pu) for kinetic energy ``K`` (pu s)."""
    return np.sqrt(2.0 * np.maximum(np.asarray(K_pu_s, dtype=float), 0.0)
                   / rotor_constants(params).M_s)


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
        Whether the pitch change stayed within ``turbine.pitch_rate_max``.
    """

    omega_pu: float
    beta_deg: float
    p_dfig_pu: float
    curtailed_pu_s: float
    pitch_rate_ok: bool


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
    """

    def __init__(self, params: SystemParams, dt_s: float, omega0_pu: float, n_sub: int = 4):
        self.params = params
        self.dt_s = float(dt_s)
        self.n_sub = int(n_sub)
        self.omega_pu = float(omega0_pu)
        self.beta_deg = 0.0

    def step(self, p_ael_pu: float, ael_on: bool, v_mps: float, beta_ref_deg: float = 0.0
             ) -> PlantSample:
        """Advance one step with the electrolyzer at ``p_ael_pu`` (pu) and wind ``v_mps`` (m/s).

        ``beta_ref_deg`` is a minimum pitch (explicit curtailment request, deg); the speed limit
        ``omega_C`` is held by the pitch on top of it.
        """
        p = self.params
        c = rotor_constants(p)
        p_dfig = float(dfig_power_for_ael_pu(p_ael_pu, p.losses)) if ael_on else 0.0
        beta_base = max(float(beta_ref_deg), p.turbine.pitch_min, 0.0)
        h = self.dt_s / self.n_sub
        w, beta_hold, curtailed = self.omega_pu, None, 0.0
        beta_used = beta_base
        for _ in range(self.n_sub):
            w_new = rotor_step(p, w, v_mps, beta_base, p_dfig, h, n_sub=1)
            if w_new > c.omega_max:
                if beta_hold is None:
                    beta_hold = max(curtail_pitch(p, c.omega_max, v_mps, p_dfig), beta_base)
                # pitch holds omega_C: energy above it is shed
                e_free = 0.5 * c.M_s * (w_new ** 2 - c.omega_max ** 2)
                curtailed += max(e_free, 0.0)
                w_new, beta_used = c.omega_max, beta_hold
            else:
                beta_used = beta_base
            w = w_new
        # pitch energy with the base pitch (explicit requests)
        if beta_base > 0.0:
            curtailed += h * self.n_sub * max(
                net_aero_pu(p, w, v_mps, 0.0) - net_aero_pu(p, w, v_mps, beta_base), 0.0)
        rate_ok = abs(beta_used - self.beta_deg) <= p.turbine.pitch_rate_max * self.dt_s + 1e-9
        self.omega_pu, self.beta_deg = w, beta_used
        return PlantSample(w, beta_used, p_dfig, curtailed, rate_ok)
