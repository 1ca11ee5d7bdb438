"""One-mass and two-mass drive trains, referred to the generator (high-speed) shaft.

Speeds are per unit of the synchronous generator speed ``omega_m_base = 2 pi f / p`` (rad/s);
torques are in N m on the high-speed shaft, ``T_m`` driving (aerodynamic), ``T_e`` braking
(generator electromagnetic torque in generator convention, positive when generating). Each mass
follows the rotor equation of :func:`swse_opt.components.rotor.rotor_accel` (torques divided by
the torque base ``base.T``).
"""

from __future__ import annotations

from ..params import DrivetrainParams
from ..units import BaseValues
from .base import Component, Signals
from .rotor import friction_pu, inertia_pu_s, rotor_accel

__all__ = ["one_mass_model", "two_mass_model", "drivetrain_model"]


def one_mass_model(d: DrivetrainParams, base: BaseValues) -> Component:
    """Lumped inertia ``J = J_turbine + J_gen``.

    ``J omega_b domega/dt = T_m - T_e - F omega_b omega`` (omega in pu, d/dt in pu/s).
    Outputs ``omega_g`` = ``omega_t`` = omega (pu).
    """
    sig = Signals()
    w = sig("omega", "pu", "generator speed")
    T_m = sig("T_m", "N*m", "aerodynamic torque (HSS)")
    T_e = sig("T_e", "N*m", "electromagnetic torque, generator convention")
    wb = base.omega_m
    dw = rotor_accel(w, T_m / base.T, T_e / base.T, inertia_pu_s(d.J_turbine + d.J_gen, wb, base.P),
                     friction_pu(d.F_friction, wb, base.P))
    sig.describe("omega_g", "pu", "generator speed")
    sig.describe("omega_t", "pu", "turbine speed (HSS-referred)")
    return Component.build("drivetrain", sig, x=("omega",), u=("T_m", "T_e"), ode={"omega": dw},
                           y={"omega_g": w, "omega_t": w})


def two_mass_model(d: DrivetrainParams, base: BaseValues) -> Component:
    """Turbine and generator inertias coupled by a shaft (stiffness K, mutual damping D).

    States ``omega_t``, ``omega_g`` (pu) and shaft twist ``theta_tw`` (rad, HSS).
    ``T_sh = K theta_tw + D omega_b (omega_t - omega_g)``;
    ``J_t omega_b domega_t/dt = T_m - T_sh``; ``J_g omega_b domega_g/dt = T_sh - T_e - F omega_b omega_g``;
    ``dtheta_tw/dt = omega_b (omega_t - omega_g)``.
    """
    sig = Signals()
    wt = sig("omega_t", "pu", "turbine speed (HSS-referred)")
    wg = sig("omega_g", "pu", "generator speed")
    th = sig("theta_tw", "rad", "shaft twist (HSS)")
    T_m = sig("T_m", "N*m", "aerodynamic torque (HSS)")
    T_e = sig("T_e", "N*m", "electromagnetic torque, generator convention")
    wb = base.omega_m
    T_sh = d.K_shaft * th + d.D_shaft * wb * (wt - wg)
    Tb = base.T
    ode = {
        "omega_t": rotor_accel(wt, T_m / Tb, T_sh / Tb, inertia_pu_s(d.J_turbine, wb, base.P), 0.0),
        "omega_g": rotor_accel(wg, T_sh / Tb, T_e / Tb, inertia_pu_s(d.J_gen, wb, base.P),
                               friction_pu(d.F_friction, wb, base.P)),
        "theta_tw": wb * (wt - wg),
    }
    sig.describe("T_sh", "N*m", "shaft torque")
    sig.describe("omega", "pu", "generator speed")
    return Component.build("drivetrain", sig, x=("omega_t", "omega_g", "theta_tw"),
                           u=("T_m", "T_e"), ode=ode, y={"T_sh": T_sh, "omega": wg})


def drivetrain_model(d: DrivetrainParams, base: BaseValues) -> Component:
    """The drive train selected by ``d.model`` (``"one-mass"`` or ``"two-mass"``)."""
    return one_mass_model(d, base) if d.model == "one-mass" else two_mass_model(d, base)
