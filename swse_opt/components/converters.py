"""Averaged back-to-back (MSC + DC link + LSC) converter of the DFIG rotor circuit.

Averaged model (no switching ripple), SI units, dq quantities amplitude-invariant (peak) in the
same sine-based Park frame as :mod:`swse_opt.components.dfig`.

Power flows and signs
---------------------
* ``P_msc`` (W): power from the rotor into the MSC AC terminals, ``-P_r`` where
  ``P_r = 1.5 (u_qr i_qr + u_dr i_dr)`` is the rotor power absorbed in the DFIG's motor
  convention (rotor quantities stator-referred; the power is invariant under referral).
* ``P_lsc`` (W): power from the LSC AC terminals into the coupling inductor,
  ``1.5 (u_cd i_gd + u_cq i_gq)``; ``i_g`` flows from the LSC towards the AC bus.
* Conduction losses ``P_loss = 1.5 R_on (i_d^2 + i_q^2)`` per converter (the 3/2 factor turns
  amplitude-invariant dq currents into the sum over three phases of ``R_on i_k^2``). The MSC
  loss uses the *actual* rotor current ``turns_ratio * i_r'``.
* DC link, energy balance: ``C u_dc du_dc/dt = P_msc - P_lsc - P_loss_msc - P_loss_lsc``.
* Coupling inductor (same dq structure as the machine equations)::

      L_g di_gd/dt = u_cd - u_gd - R_g i_gd + w L_g i_gq
      L_g di_gq/dt = u_cq - u_gq - R_g i_gq - w L_g i_gd

  ``P_g``, ``Q_g`` are the powers delivered to the AC bus (``u_g``), so in steady state
  ``P_msc = P_g + P_loss_msc + P_loss_lsc + P_loss_Rg``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from ..errors import InputError
from ..params import ConverterParams, DfigParams
from .base import Component, Signals

__all__ = ["b2b_model", "B2bSteadyState", "b2b_steady_state"]


def _powers(conv: ConverterParams, dfig: DfigParams, u_qr, u_dr, i_qr, i_dr, u_cd, u_cq,
            u_gd, u_gq, i_gd, i_gq):
    """Power terms (W, var) shared by the model and the steady-state solver."""
    k2 = dfig.turns_ratio ** 2
    i_g2 = i_gd ** 2 + i_gq ** 2
    return {
        "P_msc": -1.5 * (u_qr * i_qr + u_dr * i_dr),
        "P_lsc": 1.5 * (u_cd * i_gd + u_cq * i_gq),
        "P_loss_msc": 1.5 * conv.R_on * k2 * (i_qr ** 2 + i_dr ** 2),
        "P_loss_lsc": 1.5 * conv.R_on * i_g2,
        "P_loss_Rg": 1.5 * conv.R_g * i_g2,
        "P_g": 1.5 * (u_gd * i_gd + u_gq * i_gq),
        "Q_g": 1.5 * (u_gq * i_gd - u_gd * i_gq),
    }


def b2b_model(converter_params: ConverterParams, dfig_params: DfigParams) -> Component:
    """Averaged back-to-back converter: DC-link voltage and LSC inductor currents.

    Parameters
    ----------
    converter_params : ConverterParams
        ``C_dc`` (F), ``R_on`` (ohm, per phase, averaged), ``L_g`` (H), ``R_g`` (ohm).
    dfig_params : DfigParams
        Only ``turns_ratio`` (stator/rotor) is used, to compute the actual rotor current.

    Returns
    -------
    Component
        States ``u_dc`` (V), ``i_gd``, ``i_gq`` (A, LSC to bus). Inputs ``u_qr, u_dr`` (V)
        and ``i_qr, i_dr`` (A): rotor voltage and current, stator-referred, motor convention
        (the DFIG's names, so they connect by name); ``u_cd, u_cq`` (V): LSC AC terminal
        voltage; ``u_gd, u_gq`` (V): AC bus voltage; ``omega`` (rad/s): frame speed.
        Outputs (W, var): ``P_msc, P_lsc, P_loss_msc, P_loss_lsc, P_loss_Rg, P_loss``
        (all three), ``P_g, Q_g`` (to the bus), ``P_dc`` (into the capacitor); ``E_dc`` (J);
        ``m_msc, m_lsc`` (-): modulation indices ``2 |u| / u_dc`` with the actual rotor
        voltage for the MSC (1 = limit of sine PWM, 1.155 of SVPWM).

    Notes
    -----
    ``du_dc/dt`` contains ``1/u_dc``: the model is valid for ``u_dc > 0`` only (a precharged
    DC link).
    """
    c, k = converter_params, dfig_params.turns_ratio
    sig = Signals()
    u_dc = sig("u_dc", "V", "DC-link voltage")
    i_gd = sig("i_gd", "A", "LSC d current (towards the bus)")
    i_gq = sig("i_gq", "A", "LSC q current (towards the bus)")
    u_qr = sig("u_qr", "V", "rotor q voltage (stator-referred)")
    u_dr = sig("u_dr", "V", "rotor d voltage (stator-referred)")
    i_qr = sig("i_qr", "A", "rotor q current (stator-referred, into the rotor)")
    i_dr = sig("i_dr", "A", "rotor d current (stator-referred, into the rotor)")
    u_cd = sig("u_cd", "V", "LSC AC terminal d voltage")
    u_cq = sig("u_cq", "V", "LSC AC terminal q voltage")
    u_gd = sig("u_gd", "V", "AC bus d voltage")
    u_gq = sig("u_gq", "V", "AC bus q voltage")
    omega = sig("omega", "rad/s", "frame angular speed (electrical)")

    pw = _powers(c, dfig_params, u_qr, u_dr, i_qr, i_dr, u_cd, u_cq, u_gd, u_gq, i_gd, i_gq)
    P_dc = pw["P_msc"] - pw["P_lsc"] - pw["P_loss_msc"] - pw["P_loss_lsc"]
    ode = {
        "u_dc": P_dc / (c.C_dc * u_dc),
        "i_gd": (u_cd - u_gd - c.R_g * i_gd + omega * c.L_g * i_gq) / c.L_g,
        "i_gq": (u_cq - u_gq - c.R_g * i_gq - omega * c.L_g * i_gd) / c.L_g,
    }
    y = dict(pw)
    y["P_loss"] = pw["P_loss_msc"] + pw["P_loss_lsc"] + pw["P_loss_Rg"]
    y["P_dc"] = P_dc
    y["E_dc"] = 0.5 * c.C_dc * u_dc ** 2
    y["m_msc"] = 2.0 * ca.sqrt(u_qr ** 2 + u_dr ** 2) / (k * u_dc)
    y["m_lsc"] = 2.0 * ca.sqrt(u_cd ** 2 + u_cq ** 2) / u_dc
    for name, unit, label in [
        ("P_msc", "W", "rotor -> MSC AC power"), ("P_lsc", "W", "LSC AC power towards the bus"),
        ("P_loss_msc", "W", "MSC conduction loss"), ("P_loss_lsc", "W", "LSC conduction loss"),
        ("P_loss_Rg", "W", "coupling-inductor resistive loss"),
        ("P_loss", "W", "total back-to-back loss"),
        ("P_g", "W", "active power delivered to the AC bus"),
        ("Q_g", "var", "reactive power delivered to the AC bus"),
        ("P_dc", "W", "net power into the DC-link capacitor"),
        ("E_dc", "J", "DC-link stored energy"),
        ("m_msc", "-", "MSC modulation index 2|u_r|/u_dc (actual rotor voltage)"),
        ("m_lsc", "-", "LSC modulation index 2|u_c|/u_dc"),
    ]:
        sig.describe(name, unit, label)
    return Component.build("b2b", sig, x=("u_dc", "i_gd", "i_gq"),
                           u=("u_qr", "u_dr", "i_qr", "i_dr", "u_cd", "u_cq", "u_gd", "u_gq",
                              "omega"),
                           ode=ode, y=y)


@dataclass(frozen=True)
class B2bSteadyState:
    """Balanced operating point of :func:`b2b_model` (all derivatives zero).

    Attributes
    ----------
    u_dc : float
        DC-link voltage (V).
    i_gd, i_gq : float
        LSC currents towards the bus (A, peak dq).
    u_cd, u_cq : float
        LSC AC terminal voltage (V, peak dq).
    P_msc, P_lsc, P_loss_msc, P_loss_lsc, P_loss_Rg, P_g, Q_g : float
        Powers (W, var), as the model outputs of the same names.
    """

    u_dc: float
    i_gd: float
    i_gq: float
    u_cd: float
    u_cq: float
    P_msc: float
    P_lsc: float
    P_loss_msc: float
    P_loss_lsc: float
    P_loss_Rg: float
    P_g: float
    Q_g: float

    def states(self) -> dict[str, float]:
        """State values of :func:`b2b_model` at this point."""
        return {"u_dc": self.u_dc, "i_gd": self.i_gd, "i_gq": self.i_gq}


def b2b_steady_state(converter_params: ConverterParams, dfig_params: DfigParams, u_qr: float,
                     u_dr: float, i_qr: float, i_dr: float, u_gd: float, u_gq: float,
                     omega: float, i_gq: float = 0.0,
                     u_dc: float | None = None) -> B2bSteadyState:
    """LSC current and voltage that keep the DC link balanced for a given rotor operating point.

    Solves ``P_msc - P_loss_msc = P_g + 1.5 (R_on + R_g) |i_g|^2`` for ``i_gd`` (quadratic,
    the root that tends to the lossless ``i_gd`` as the resistances vanish) with ``i_gq``
    given, then ``u_c`` from the inductor equations with ``d/dt = 0``.

    Parameters
    ----------
    converter_params : ConverterParams
        Converter data.
    dfig_params : DfigParams
        Only ``turns_ratio`` is used.
    u_qr, u_dr, i_qr, i_dr : float
        Rotor voltage (V) and current (A), stator-referred, motor convention.
    u_gd, u_gq : float
        AC bus voltage (V, peak dq); ``u_gd > 0`` expected (e.g. SVO, ``u_gq = 0``).
    omega : float
        Frame speed (rad/s, electrical).
    i_gq : float, optional
        LSC q current (A); 0 (default) with SVO means unity power factor at the bus.
    u_dc : float, optional
        DC-link voltage (V), default ``converter_params.U_dc``.

    Returns
    -------
    B2bSteadyState

    Raises
    ------
    ValueError
        If no real solution exists (the rotor power cannot be exchanged at this voltage).
    """
    c = converter_params
    u_dc = c.U_dc if u_dc is None else u_dc
    k2 = dfig_params.turns_ratio ** 2
    P_avail = -1.5 * (u_qr * i_qr + u_dr * i_dr) - 1.5 * c.R_on * k2 * (i_qr ** 2 + i_dr ** 2)
    r = 1.5 * (c.R_on + c.R_g)
    b = 1.5 * u_gd
    cc = r * i_gq ** 2 + 1.5 * u_gq * i_gq - P_avail
    disc = b * b - 4.0 * r * cc
    if disc < 0.0 or b <= 0.0:
        raise InputError(f"no balanced LSC current for P_avail = {P_avail:.6g} W at "
                         f"u_gd = {u_gd:.6g} V")
    i_gd = -2.0 * cc / (b + math.sqrt(disc))  # small root, stable form
    u_cd = u_gd + c.R_g * i_gd - omega * c.L_g * i_gq
    u_cq = u_gq + c.R_g * i_gq + omega * c.L_g * i_gd
    pw = _powers(c, dfig_params, u_qr, u_dr, i_qr, i_dr, u_cd, u_cq, u_gd, u_gq, i_gd, i_gq)
    return B2bSteadyState(u_dc=u_dc, i_gd=i_gd, i_gq=i_gq, u_cd=u_cd, u_cq=u_cq, **pw)
