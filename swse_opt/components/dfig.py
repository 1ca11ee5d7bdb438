"""Doubly-fed induction generator: Park transform, dq model, SVO relations, steady state.

Conventions (all SI; rotor quantities referred to the stator)
-------------------------------------------------------------
* **Park** (:func:`park`, :func:`inv_park`): sine-based, amplitude-invariant, q-axis aligned with
  phase a at ``theta = 0`` (MATLAB/SPS convention used by the seed paper). A balanced set
  ``x_a = X sin(theta)`` maps to ``(d, q) = (X, 0)``; ``x_a = X cos(theta)`` maps to ``(0, X)``.
  The q-axis leads the d-axis by 90 deg, so the dq equations below are the usual ones and
  ``p = 1.5 (u_d i_d + u_q i_q)``, ``q = 1.5 (u_q i_d - u_d i_q)`` (Akagi p-q theory).
  Under stator-voltage orientation (SVO, ``u_sq = 0``) the Park angle is the angle of the
  *sine* of phase a (``u_a = |u| sin(theta)``): that is a 90 deg shift of the PLL angle with
  respect to a cosine-based Park, not a sign change of the dq relations.
* **Machine equations**: MATLAB Asynchronous Machine, **motor convention** (MathWorks
  Asynchronous Machine block documentation). Currents flow *into* the windings; ``P_s``, ``Q_s``, ``P_r``, ``Q_r`` are powers
  *absorbed* by the stator/rotor windings; ``T_e > 0`` is motoring. In generator operation
  ``P_s < 0`` and ``T_e < 0``. Outputs ``P_s_gen = -P_s``, ``Q_s_gen = -Q_s``,
  ``P_r_gen = -P_r`` and ``T_e_gen = -T_e`` give the generator convention (power delivered).
* **Mechanics**: ``omega_m`` is the generator shaft speed (mechanical rad/s), the electrical
  rotor speed is ``omega_r = p omega_m``. ``T_m`` is the *driving* torque applied by the
  turbine shaft (N m, **positive in generator mode**; MATLAB's ``Tm`` is ``-T_m``):
  ``J d(omega_m)/dt = T_m + T_e - F omega_m``.
* Slip ``s = (omega_s - omega_r) / omega_s``; subsynchronous generation has ``s > 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..params import DfigParams, DrivetrainParams
from .base import Component, Signals

__all__ = [
    "park", "inv_park", "dfig_model", "DfigSteadyState", "dfig_steady_state",
    "svo_steady_circuit",
    "i_rd_for_power", "i_rq_for_reactive", "svo_stator_power", "SvoRelations", "svo_relations",
]

_TWO_PI_3 = 2.0 * math.pi / 3.0
_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def _trig(*args):
    """(sin, cos) of CasADi if any argument is symbolic/DM, else of numpy."""
    if any(isinstance(a, _CASADI_TYPES) for a in args):
        return ca.sin, ca.cos
    return np.sin, np.cos


def park(a, b, c, theta):
    """Sine-based amplitude-invariant Park transform, q-axis on phase a at ``theta = 0``.

    ``d = 2/3 [a sin(th) + b sin(th - 2pi/3) + c sin(th + 2pi/3)]``,
    ``q = 2/3 [a cos(th) + b cos(th - 2pi/3) + c cos(th + 2pi/3)]``.
    The zero sequence ``(a + b + c)/3`` is discarded.

    Parameters
    ----------
    a, b, c : float, ndarray or CasADi expression
        Phase quantities (any unit, e.g. V or A instantaneous values).
    theta : float, ndarray or CasADi expression
        Frame angle (rad, electrical).

    Returns
    -------
    d, q : same type as the inputs
        dq components (same unit as the phase quantities; amplitude-invariant, i.e. a
        balanced set of peak ``X`` has ``sqrt(d^2 + q^2) = X``).
    """
    sin, cos = _trig(a, b, c, theta)
    d = (2.0 / 3.0) * (a * sin(theta) + b * sin(theta - _TWO_PI_3) + c * sin(theta + _TWO_PI_3))
    q = (2.0 / 3.0) * (a * cos(theta) + b * cos(theta - _TWO_PI_3) + c * cos(theta + _TWO_PI_3))
    return d, q


def inv_park(d, q, theta, zero=0.0):
    """Inverse of :func:`park`: ``x_k = d sin(th_k) + q cos(th_k) + zero``.

    Parameters
    ----------
    d, q : float, ndarray or CasADi expression
        dq components (any unit).
    theta : float, ndarray or CasADi expression
        Frame angle (rad, electrical); ``th_k = theta, theta - 2pi/3, theta + 2pi/3``.
    zero : float, optional
        Zero-sequence component added to every phase (same unit), default 0.

    Returns
    -------
    a, b, c : same type as the inputs
        Phase quantities.
    """
    sin, cos = _trig(d, q, theta)
    a = d * sin(theta) + q * cos(theta) + zero
    b = d * sin(theta - _TWO_PI_3) + q * cos(theta - _TWO_PI_3) + zero
    c = d * sin(theta + _TWO_PI_3) + q * cos(theta + _TWO_PI_3) + zero
    return a, b, c


# ----------------------------------------------------------------------------- dq model

def _currents(dfig: DfigParams, psi_qs, psi_ds, psi_qr, psi_dr):
    """Winding currents (A) from flux linkages (V s) by inverting the inductance matrix."""
    L_s, L_r, L_m = dfig.L_ls + dfig.L_m, dfig.L_lr + dfig.L_m, dfig.L_m
    det = L_s * L_r - L_m ** 2
    i_qs = (L_r * psi_qs - L_m * psi_qr) / det
    i_ds = (L_r * psi_ds - L_m * psi_dr) / det
    i_qr = (L_s * psi_qr - L_m * psi_qs) / det
    i_dr = (L_s * psi_dr - L_m * psi_ds) / det
    return i_qs, i_ds, i_qr, i_dr


def dfig_model(dfig_params: DfigParams, frame: str = "synchronous", J: float | None = None,
               F: float | None = None, drivetrain: DrivetrainParams | None = None,
               shaft: bool = True) -> Component:
    """Fifth-order dq model of the DFIG (flux linkages + shaft speed), SI units.

    States ``psi_qs, psi_ds, psi_qr, psi_dr`` (V s, peak, amplitude-invariant dq) and
    ``omega_m`` (rad/s, mechanical). Equations (MATLAB Asynchronous Machine block, motor convention)::

        dpsi_qs/dt = u_qs - R_s i_qs - w psi_ds
        dpsi_ds/dt = u_ds - R_s i_ds + w psi_qs
        dpsi_qr/dt = u_qr - R_r i_qr - (w - w_r) psi_dr
        dpsi_dr/dt = u_dr - R_r i_dr + (w - w_r) psi_qr
        J domega_m/dt = T_m + T_e - F omega_m,   T_e = 1.5 p (psi_ds i_qs - psi_qs i_ds)

    with ``w`` the frame speed and ``w_r = p omega_m``.

    Parameters
    ----------
    dfig_params : DfigParams
        Machine data (ohm, H, rotor stator-referred).
    frame : {"synchronous", "stationary", "rotor"}
        Reference frame. ``"synchronous"``: the frame speed ``omega`` (rad/s, electrical) is an
        input (normally the stator angular frequency); ``"stationary"``: ``omega = 0``;
        ``"rotor"``: ``omega = p omega_m``. The latter two have no ``omega`` input.
    J : float, optional
        Inertia on the generator shaft (kg m^2). Default ``J_turbine + J_gen`` of
        ``drivetrain`` (one-mass lumping); pass ``J_gen`` alone when a separate shaft model
        supplies ``T_m``.
    F : float, optional
        Viscous friction (N m s/rad). Default ``drivetrain.F_friction``, or 0 without
        ``drivetrain``.
    drivetrain : DrivetrainParams, optional
        Source of the defaults of ``J`` and ``F``.
    shaft : bool, optional
        True (default): ``omega_m`` is a state with the shaft equation above. False: the
        electrical model only (four flux states); ``omega_m`` (rad/s) is an input supplied by a
        separate drive-train model, ``T_m``, ``J`` and ``F`` are not used.

    Returns
    -------
    Component
        Inputs ``u_qs, u_ds, u_qr, u_dr`` (V), ``T_m`` (N m, driving torque, > 0 generating)
        and, for the synchronous frame, ``omega`` (rad/s). Outputs: currents ``i_qs, i_ds,
        i_qr, i_dr`` (A), ``T_e`` (N m, motor convention), ``T_e_gen`` (N m), ``P_s, Q_s,
        P_r, Q_r`` (W, var, absorbed, motor convention), ``P_s_gen, Q_s_gen, P_r_gen``
        (delivered), ``P_mech`` (W, ``T_e omega_m``), ``P_cu`` (W, copper losses),
        ``omega_r`` (rad/s electrical).

    Raises
    ------
    ValueError
        Unknown ``frame``, or neither ``J`` nor ``drivetrain`` given, or ``J <= 0``.
    """
    if frame not in ("synchronous", "stationary", "rotor"):
        raise InputError(f"frame {frame!r} is not one of 'synchronous', 'stationary', 'rotor'")
    if not shaft:
        J, F = 1.0, 0.0
    elif J is None:
        if drivetrain is None:
            raise InputError("dfig_model needs the shaft inertia: pass J (kg m^2) or drivetrain")
        J = drivetrain.J_turbine + drivetrain.J_gen
    if F is None:
        F = drivetrain.F_friction if drivetrain is not None else 0.0
    if not J > 0.0:
        raise InputError(f"inertia J = {J!r} kg m^2 must be positive")
    d = dfig_params
    p = d.pole_pairs
    sig = Signals()
    psi_qs = sig("psi_qs", "V*s", "stator q flux linkage")
    psi_ds = sig("psi_ds", "V*s", "stator d flux linkage")
    psi_qr = sig("psi_qr", "V*s", "rotor q flux linkage (stator-referred)")
    psi_dr = sig("psi_dr", "V*s", "rotor d flux linkage (stator-referred)")
    omega_m = sig("omega_m", "rad/s", "generator shaft speed (mechanical)")
    u_qs = sig("u_qs", "V", "stator q voltage")
    u_ds = sig("u_ds", "V", "stator d voltage")
    u_qr = sig("u_qr", "V", "rotor q voltage (stator-referred)")
    u_dr = sig("u_dr", "V", "rotor d voltage (stator-referred)")
    inputs = ["u_qs", "u_ds", "u_qr", "u_dr"]
    if shaft:
        T_m = sig("T_m", "N*m", "turbine driving torque on the generator shaft (> 0 generating)")
        inputs.append("T_m")
    else:
        inputs.append("omega_m")
    if frame == "synchronous":
        omega = sig("omega", "rad/s", "frame angular speed (electrical)")
        inputs.append("omega")
    elif frame == "stationary":
        omega = 0.0
    else:
        omega = p * omega_m
    omega_r = p * omega_m

    i_qs, i_ds, i_qr, i_dr = _currents(d, psi_qs, psi_ds, psi_qr, psi_dr)
    T_e = 1.5 * p * (psi_ds * i_qs - psi_qs * i_ds)
    ode = {
        "psi_qs": u_qs - d.R_s * i_qs - omega * psi_ds,
        "psi_ds": u_ds - d.R_s * i_ds + omega * psi_qs,
        "psi_qr": u_qr - d.R_r * i_qr - (omega - omega_r) * psi_dr,
        "psi_dr": u_dr - d.R_r * i_dr + (omega - omega_r) * psi_qr,
    }
    if shaft:
        ode["omega_m"] = (T_m + T_e - F * omega_m) / J
    P_s = 1.5 * (u_qs * i_qs + u_ds * i_ds)
    Q_s = 1.5 * (u_qs * i_ds - u_ds * i_qs)
    P_r = 1.5 * (u_qr * i_qr + u_dr * i_dr)
    Q_r = 1.5 * (u_qr * i_dr - u_dr * i_qr)
    y = {
        "i_qs": i_qs, "i_ds": i_ds, "i_qr": i_qr, "i_dr": i_dr,
        "T_e": T_e, "T_e_gen": -T_e,
        "P_s": P_s, "Q_s": Q_s, "P_r": P_r, "Q_r": Q_r,
        "P_s_gen": -P_s, "Q_s_gen": -Q_s, "P_r_gen": -P_r,
        "P_mech": T_e * omega_m,
        "P_cu": 1.5 * (d.R_s * (i_qs ** 2 + i_ds ** 2) + d.R_r * (i_qr ** 2 + i_dr ** 2)),
        "omega_r": omega_r,
    }
    for name, unit, label in [
        ("i_qs", "A", "stator q current"), ("i_ds", "A", "stator d current"),
        ("i_qr", "A", "rotor q current (referred)"), ("i_dr", "A", "rotor d current (referred)"),
        ("T_e", "N*m", "electromagnetic torque (motor)"), ("T_e_gen", "N*m", "braking torque"),
        ("P_s", "W", "stator P absorbed"), ("Q_s", "var", "stator Q absorbed"),
        ("P_r", "W", "rotor P absorbed"), ("Q_r", "var", "rotor Q absorbed"),
        ("P_s_gen", "W", "stator P delivered"), ("Q_s_gen", "var", "stator Q delivered"),
        ("P_r_gen", "W", "rotor P delivered to the MSC"), ("P_cu", "W", "copper losses"),
        ("P_mech", "W", "T_e omega_m (motor convention)"),
        ("omega_r", "rad/s", "electrical rotor speed"),
    ]:
        sig.describe(name, unit, label)
    x = ("psi_qs", "psi_ds", "psi_qr", "psi_dr") + (("omega_m",) if shaft else ())
    return Component.build(f"dfig_{frame}", sig, x=x, u=tuple(inputs), ode=ode, y=y)


# ----------------------------------------------------------------------------- SVO relations
# Synchronous frame, d-axis on the stator voltage (u_sq = 0), R_s neglected, steady stator flux
# (stator-voltage orientation, e.g. Abad et al., Doubly Fed Induction Machine, Wiley-IEEE 2011): psi_sd = 0, psi_sq = -u_sd/w_s, i_sd = -(L_m/L_s) i_rd,
# i_sq = -u_sd/(w_s L_s) - (L_m/L_s) i_rq. All arguments may be floats, arrays or CasADi
# expressions; powers are absorbed (motor convention: generation has P_s < 0).

def _ls_lm(dfig: DfigParams):
    return dfig.L_ls + dfig.L_m, dfig.L_m


def i_rd_for_power(P_s, u_sd, dfig: DfigParams):
    """Rotor d current for a stator active power under SVO: ``i_rd = -P_s L_s/(1.5 u_sd L_m)``.

    Parameters
    ----------
    P_s : float, ndarray or CasADi expression
        Stator active power absorbed (W).
    u_sd : float, ndarray or CasADi expression
        Stator d voltage = phase-voltage peak under SVO (V).
    dfig : DfigParams
        Machine data.

    Returns
    -------
    i_rd : same type
        Rotor d current, stator-referred (A, peak).
    """
    L_s, L_m = _ls_lm(dfig)
    return -P_s * L_s / (1.5 * u_sd * L_m)


def i_rq_for_reactive(Q_s, u_sd, omega_s, dfig: DfigParams):
    """Rotor q current for a stator reactive power under SVO.

    Inverts ``Q_s = 1.5 u_sd^2/(omega_s L_s) + 1.5 u_sd (L_m/L_s) i_rq``.

    Parameters
    ----------
    Q_s : float, ndarray or CasADi expression
        Stator reactive power absorbed (var).
    u_sd : float, ndarray or CasADi expression
        Stator d voltage (V, peak phase).
    omega_s : float, ndarray or CasADi expression
        Stator angular frequency (rad/s, electrical).
    dfig : DfigParams
        Machine data.

    Returns
    -------
    i_rq : same type
        Rotor q current, stator-referred (A, peak).
    """
    L_s, L_m = _ls_lm(dfig)
    return (Q_s - 1.5 * u_sd ** 2 / (omega_s * L_s)) * L_s / (1.5 * u_sd * L_m)


def svo_stator_power(i_rd, i_rq, u_sd, omega_s, dfig: DfigParams):
    """Stator powers from rotor currents under SVO (inverse of the two functions above).

    Parameters
    ----------
    i_rd, i_rq : float, ndarray or CasADi expression
        Rotor dq currents, stator-referred (A, peak).
    u_sd, omega_s : float, ndarray or CasADi expression
        Stator d voltage (V, peak phase) and angular frequency (rad/s).
    dfig : DfigParams
        Machine data.

    Returns
    -------
    P_s, Q_s : same type
        Stator active (W) and reactive (var) power absorbed.
    """
    g = svo_relations(dfig, u_sd, omega_s)
    return g.K_P * i_rd, g.Q_mag + g.K_Q * i_rq


@dataclass(frozen=True)
class SvoRelations:
    """SVO gains: ``P_s = K_P i_rd`` (W/A, K_P < 0), ``Q_s = Q_mag + K_Q i_rq`` (var/A, var)."""

    K_P: float
    K_Q: float
    Q_mag: float


def svo_relations(dfig: DfigParams, u_sd, omega_s) -> SvoRelations:
    """Gains of the SVO power relations (SVO, amplitude-invariant Park: ``|K_P| = 1.5 u_sd L_m/L_s``).

    Parameters
    ----------
    dfig : DfigParams
        Machine data.
    u_sd : float
        Stator d voltage (V, peak phase), e.g. ``sqrt(2/3) U_ll``.
    omega_s : float
        Stator angular frequency (rad/s, electrical).

    Returns
    -------
    SvoRelations
        ``K_P`` (W/A), ``K_Q`` (var/A), ``Q_mag`` (var, magnetising power at ``i_rq = 0``).
    """
    L_s, L_m = _ls_lm(dfig)
    k = 1.5 * u_sd * L_m / L_s
    return SvoRelations(K_P=-k, K_Q=k, Q_mag=1.5 * u_sd ** 2 / (omega_s * L_s))


# ----------------------------------------------------------------------------- steady state

@dataclass(frozen=True)
class DfigSteadyState:
    """Steady operating point in the synchronous SVO frame (``u_sq = 0``), motor convention.

    Voltages and currents are dq peak values (amplitude-invariant); rotor quantities are
    stator-referred unless named ``*_actual`` (rotor side, via ``turns_ratio``).

    Attributes
    ----------
    omega_s, omega_r : float
        Stator and electrical rotor angular speeds (rad/s).
    omega_m : float
        Generator shaft speed (rad/s, mechanical).
    slip : float
        ``(omega_s - omega_r)/omega_s`` (-).
    u_sd, u_sq, i_sd, i_sq : float
        Stator voltage (V) and current (A).
    u_rd, u_rq, i_rd, i_rq : float
        Rotor voltage (V) and current (A), stator-referred.
    psi_sd, psi_sq, psi_rd, psi_rq : float
        Flux linkages (V s).
    U_r, U_r_actual : float
        Rotor voltage magnitude, phase peak (V), stator-referred / actual rotor side.
    U_r_ll_actual : float
        Actual rotor voltage, line-to-line RMS (V).
    I_s, I_r, I_r_actual : float
        Current magnitudes, peak (A).
    P_s, Q_s, P_r, Q_r : float
        Powers absorbed by stator and rotor (W, var).
    T_e : float
        Electromagnetic torque (N m, motor convention).
    P_mech : float
        ``T_e omega_m`` (W); in generator mode ``-P_mech`` is the converted shaft power.
    P_cu_s, P_cu_r : float
        Stator and rotor copper losses (W).
    T_m : float
        Turbine driving torque that holds the speed, ``-T_e + F omega_m`` (N m).
    """

    omega_s: float
    omega_r: float
    omega_m: float
    slip: float
    u_sd: float
    u_sq: float
    i_sd: float
    i_sq: float
    u_rd: float
    u_rq: float
    i_rd: float
    i_rq: float
    psi_sd: float
    psi_sq: float
    psi_rd: float
    psi_rq: float
    U_r: float
    U_r_actual: float
    U_r_ll_actual: float
    I_s: float
    I_r: float
    I_r_actual: float
    P_s: float
    Q_s: float
    P_r: float
    Q_r: float
    T_e: float
    P_mech: float
    P_cu_s: float
    P_cu_r: float
    T_m: float

    P_s_gen = property(lambda self: -self.P_s, doc="Stator active power delivered (W).")
    Q_s_gen = property(lambda self: -self.Q_s, doc="Stator reactive power delivered (var).")
    P_r_gen = property(lambda self: -self.P_r, doc="Rotor power delivered to the MSC (W).")
    P_mech_gen = property(lambda self: -self.P_mech,
                          doc="Shaft power converted, -T_e omega_m (W).")
    T_e_gen = property(lambda self: -self.T_e, doc="Braking torque, generator convention (N m).")

    def states(self) -> dict[str, float]:
        """State values of :func:`dfig_model` (synchronous frame) at this point."""
        return {"psi_qs": self.psi_sq, "psi_ds": self.psi_sd, "psi_qr": self.psi_rq,
                "psi_dr": self.psi_rd, "omega_m": self.omega_m}

    def inputs(self) -> dict[str, float]:
        """Input values of :func:`dfig_model` (synchronous frame) at this point."""
        return {"u_qs": self.u_sq, "u_ds": self.u_sd, "u_qr": self.u_rq, "u_dr": self.u_rd,
                "T_m": self.T_m, "omega": self.omega_s}


def svo_steady_circuit(dfig_params: DfigParams, u_sd, omega_s, slip, P_s, Q_s) -> dict:
    """Linear core of :func:`dfig_steady_state`: currents, fluxes and rotor voltage of the
    steady SVO point (``u_sq = 0``, motor convention, ``R_s`` kept), for floats, arrays or
    CasADi expressions.

    Parameters
    ----------
    dfig_params : DfigParams
    u_sd : float, ndarray or CasADi expression
        Stator d voltage = phase peak (V).
    omega_s : float
        Stator angular frequency (rad/s).
    slip : float, ndarray or CasADi expression
        ``(omega_s - omega_r)/omega_s`` (-).
    P_s, Q_s : float, ndarray or CasADi expression
        Stator active (W) and reactive (var) power *absorbed*.

    Returns
    -------
    dict
        ``i_sd, i_sq, i_rd, i_rq`` (A), ``psi_sd, psi_sq, psi_rd, psi_rq`` (V s),
        ``u_rd, u_rq`` (V), rotor quantities stator-referred.
    """
    d = dfig_params
    L_s, L_r, L_m = d.L_ls + d.L_m, d.L_lr + d.L_m, d.L_m
    w = omega_s
    # p = 1.5 u_sd i_sd, q = -1.5 u_sd i_sq (u_sq = 0)
    i_sd = P_s / (1.5 * u_sd)
    i_sq = -Q_s / (1.5 * u_sd)
    # stator equations, d/dt = 0
    psi_sd = -d.R_s * i_sq / w
    psi_sq = (d.R_s * i_sd - u_sd) / w
    # flux equations -> rotor currents and fluxes
    i_rd = (psi_sd - L_s * i_sd) / L_m
    i_rq = (psi_sq - L_s * i_sq) / L_m
    psi_rd = L_r * i_rd + L_m * i_sd
    psi_rq = L_r * i_rq + L_m * i_sq
    # rotor equations, d/dt = 0
    w_sl = slip * w
    return {"i_sd": i_sd, "i_sq": i_sq, "i_rd": i_rd, "i_rq": i_rq, "psi_sd": psi_sd,
            "psi_sq": psi_sq, "psi_rd": psi_rd, "psi_rq": psi_rq,
            "u_rq": d.R_r * i_rq + w_sl * psi_rd, "u_rd": d.R_r * i_rd - w_sl * psi_rq}


def dfig_steady_state(dfig_params: DfigParams, U_s_ll: float, f: float, slip: float,
                      P_s: float, Q_s: float, F: float = 0.0,
                      convention: str = "motor") -> DfigSteadyState:
    """Solve the steady-state dq equations for given stator voltage, frequency, slip and P/Q.

    The frame is synchronous with the d-axis on the stator voltage (``u_sd = sqrt(2/3) U_s_ll``,
    ``u_sq = 0``). The stator current follows from P/Q, the stator flux from the stator
    equations with ``R_s`` kept, the rotor current from the flux equations and the rotor
    voltage from the rotor equations: a direct (linear) solution, no iteration.

    Parameters
    ----------
    dfig_params : DfigParams
        Machine data.
    U_s_ll : float
        Stator voltage, line-to-line RMS (V), > 0.
    f : float
        Stator frequency (Hz), > 0.
    slip : float
        Slip ``(omega_s - omega_r)/omega_s`` (-); ``s < 0`` is supersynchronous.
    P_s, Q_s : float
        Stator active (W) and reactive (var) power, absorbed if ``convention = "motor"``,
        delivered if ``"generator"``.
    F : float, optional
        Viscous friction (N m s/rad), only used for ``T_m``. Default 0.
    convention : {"motor", "generator"}
        Sign convention of the given ``P_s`` and ``Q_s``. The result is always motor convention.

    Returns
    -------
    DfigSteadyState

    Raises
    ------
    ValueError
        ``U_s_ll <= 0``, ``f <= 0`` or an unknown ``convention``.
    """
    if not U_s_ll > 0.0 or not f > 0.0:
        raise InputError(f"U_s_ll = {U_s_ll!r} V and f = {f!r} Hz must be positive")
    if convention not in ("motor", "generator"):
        raise InputError(f"convention {convention!r} is not 'motor' or 'generator'")
    if convention == "generator":
        P_s, Q_s = -P_s, -Q_s
    d = dfig_params
    w = 2.0 * math.pi * f
    w_r = (1.0 - slip) * w
    u_sd, u_sq = math.sqrt(2.0 / 3.0) * U_s_ll, 0.0
    c = svo_steady_circuit(d, u_sd, w, slip, P_s, Q_s)
    i_sd, i_sq, i_rd, i_rq = c["i_sd"], c["i_sq"], c["i_rd"], c["i_rq"]
    psi_sd, psi_sq, psi_rd, psi_rq = c["psi_sd"], c["psi_sq"], c["psi_rd"], c["psi_rq"]
    u_rd, u_rq = c["u_rd"], c["u_rq"]
    T_e = 1.5 * d.pole_pairs * (psi_sd * i_sq - psi_sq * i_sd)
    omega_m = w_r / d.pole_pairs
    U_r = math.hypot(u_rd, u_rq)
    I_r = math.hypot(i_rd, i_rq)
    return DfigSteadyState(
        omega_s=w, omega_r=w_r, omega_m=omega_m, slip=slip,
        u_sd=u_sd, u_sq=u_sq, i_sd=i_sd, i_sq=i_sq,
        u_rd=u_rd, u_rq=u_rq, i_rd=i_rd, i_rq=i_rq,
        psi_sd=psi_sd, psi_sq=psi_sq, psi_rd=psi_rd, psi_rq=psi_rq,
        U_r=U_r, U_r_actual=U_r / d.turns_ratio,
        U_r_ll_actual=math.sqrt(1.5) * U_r / d.turns_ratio,
        I_s=math.hypot(i_sd, i_sq), I_r=I_r, I_r_actual=I_r * d.turns_ratio,
        P_s=1.5 * (u_sd * i_sd + u_sq * i_sq), Q_s=1.5 * (u_sq * i_sd - u_sd * i_sq),
        P_r=1.5 * (u_rd * i_rd + u_rq * i_rq), Q_r=1.5 * (u_rq * i_rd - u_rd * i_rq),
        T_e=T_e, P_mech=T_e * omega_m,
        P_cu_s=1.5 * d.R_s * (i_sd ** 2 + i_sq ** 2), P_cu_r=1.5 * d.R_r * I_r ** 2,
        T_m=-T_e + F * omega_m,
    )
