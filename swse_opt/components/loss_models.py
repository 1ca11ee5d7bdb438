"""Physical loss models of the power chain, from component data (``losses.model = "components"``).

The chain between the power the DFIG takes from the shaft (``p_dfig``, the MSC-controlled power
of the closed loop) and the electrolyzer:

* **DFIG copper losses** from the equivalent circuit (``[dfig]``): stator current at unity
  stator power factor ``I_s = P_s / (sqrt(3) U_s)``, ``P_s = P / omega`` (the stator carries
  ``P / (1 - s)``, the rotor ``-s`` of it); the rotor also carries the magnetizing current
  ``I_m = U_ph / (X_ls + X_m)`` in quadrature, ``P_cu = 3 (R_s I_s^2 + R_r (I_s^2 + I_m^2))``.
* **DFIG core loss** ``P_core`` at rated voltage and frequency (constant at the fixed 50 Hz bus).
* **Back-to-back converter** (rotor-side at the rotor current ``I_r n_s/n_r``, grid-side at the
  slip power): two-level conduction ``3 (V0 I_avg + r I_rms^2)`` with ``I_avg = 2 sqrt(2)/pi
  I_rms``, switching ``3 f_sw E_sw (I_avg/I_ref)(U_dc/U_ref)``.
* **Transformer** ``P0 + Pk (S/S_n)^2``.
* **24-pulse diode rectifier**: two diodes in series carry the DC current in every one of the
  ``bridges x parallel_per_bridge`` parallel bridges, ``2 V0 I_dc + 2 r I_dc^2 / n_par``.
* **Buck** (16 phases): threshold drop of switch or freewheeling diode ``V0 I_L`` per phase and
  switching ``f_sw E_sw (I_L / I_L,rated)`` (the winding and switch resistance ``R_L`` is part of
  the IPBC model itself and is not counted again).

The DFIG and converter terms depend on the speed; along the set's tracking curve (the speed at
which the plant runs at a given power) every term is a function of the power alone.
:func:`chain_loss_coefficients` reduces their sum to the ``c0 + c1 p + c2 p^2`` form the closed
loop, the steady solver and the schedulers evaluate (least squares over 0.05-1 pu; the residual
is reported by :func:`reduction_error_pu` and tested).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["loss_breakdown_w", "chain_loss_w", "chain_loss_coefficients", "reduction_error_pu",
           "tracking_speed_pu", "GENERATOR_TERMS"]

GENERATOR_TERMS = ("dfig_copper", "dfig_core", "b2b_conduction", "b2b_switching")
_AVG = 2.0 * math.sqrt(2.0) / math.pi   # mean |i| / rms of a sinusoid


def tracking_speed_pu(p, p_dfig_pu):
    """Generator speed (pu) at which the set's tracking curve delivers ``p_dfig_pu`` (pu).

    The eq. (1) cubic ``K omega^3`` inverted (with a region 2 1/2 the whole curve,
    :func:`swse_opt.components.turbine.tracking_speed_pu`), clipped to ``[omega_B, omega_C]``.
    """
    from .turbine import tracking_speed_pu as speed

    return speed(p_dfig_pu, p)


def _inverter_w(i_rms, u_dc, c):
    """Conduction + switching loss (W) of a three-phase two-level inverter at phase rms current."""
    i_avg = _AVG * i_rms
    cond = 3.0 * (c.igbt_V0 * i_avg + c.igbt_r * i_rms ** 2)
    sw = 3.0 * c.f_sw_b2b * c.E_sw * (i_avg / c.I_sw_ref) * (u_dc / c.U_sw_ref)
    return cond, sw


def loss_breakdown_w(p, p_dfig_pu, omega_pu=None) -> dict:
    """Every component's loss (W) at DFIG power ``p_dfig_pu`` (pu) and speed ``omega_pu``.

    Parameters
    ----------
    p : SystemParams
        A set with ``[losses.components]``.
    p_dfig_pu : float or array_like
        Power taken from the shaft by the DFIG (pu of ``P_base``).
    omega_pu : float or array_like, optional
        Generator speed (pu); default: the tracking-curve speed at that power.

    Returns
    -------
    dict
        ``dfig_copper, dfig_core, b2b_conduction, b2b_switching, transformer, rectifier,
        buck_conduction, buck_switching`` (W), and ``terminal_w`` (W): the power at the DFIG
        system's terminals (the AC bus), ``p_dfig`` less the generator-side terms.
    """
    c = p.losses.components
    if c is None:
        raise ValueError(f"{p.source}: [losses.components] is needed for component losses")
    d, g, e = p.dfig, p.grid, p.electrolyzer
    P = np.maximum(np.asarray(p_dfig_pu, dtype=float), 0.0) * p.P_base
    w = tracking_speed_pu(p, p_dfig_pu) if omega_pu is None else np.asarray(omega_pu, float)
    w = np.maximum(w, 0.05)
    slip = 1.0 - w
    # DFIG equivalent circuit: stator at unity power factor, magnetizing from the rotor side
    omega_e = 2.0 * math.pi * g.f
    u_ph = g.U_rated / math.sqrt(3.0)
    P_s = P / w
    I_s = P_s / (math.sqrt(3.0) * g.U_rated)
    I_m = u_ph / (omega_e * (d.L_ls + d.L_m))
    I_r2 = I_s ** 2 + I_m ** 2
    cu = 3.0 * (d.R_s * I_s ** 2 + d.R_r * I_r2)
    core = c.P_core + 0.0 * P
    # back-to-back converter: RSC at the rotor-side current, GSC at the slip power
    u_dc = p.converter.U_dc
    rsc_c, rsc_s = _inverter_w(np.sqrt(I_r2) * d.turns_ratio, u_dc, c)
    I_gsc = np.abs(slip * P_s) / (math.sqrt(3.0) * g.U_rated)
    gsc_c, gsc_s = _inverter_w(I_gsc, u_dc, c)
    P_term = P - cu - core - rsc_c - rsc_s - gsc_c - gsc_s
    # transformer, rectifier, buck downstream of the AC bus (at rated bus voltage)
    tr = c.tr_P0 + c.tr_Pk * (np.maximum(P_term, 0.0) / c.tr_S_n) ** 2
    from .rectifier import dc_per_ac

    u_dc2 = dc_per_ac(p.rectifier.form) * g.U_rated
    P_dc = np.maximum(P_term - tr, 0.0)
    I_dc = P_dc / u_dc2
    n_par = p.rectifier.bridges * p.rectifier.parallel_per_bridge
    rect = 2.0 * c.diode_V0 * I_dc + 2.0 * c.diode_r * I_dc ** 2 / n_par
    from .electrolyzer import stack_current_for_power

    n_ph = p.buck.groups * p.buck.phases_per_group
    P_buck_in = np.maximum(P_dc - rect, 0.0)
    I_stack = np.asarray(stack_current_for_power(e, P_buck_in), dtype=float)
    I_rated = float(stack_current_for_power(e, e.P_rated))
    I_L = I_stack / n_ph
    buck_c = n_ph * c.buck_V0 * I_L
    buck_s = n_ph * p.buck.f_sw * c.buck_E_sw * (I_L / (I_rated / n_ph))
    return {"dfig_copper": cu, "dfig_core": core, "b2b_conduction": rsc_c + gsc_c,
            "b2b_switching": rsc_s + gsc_s, "transformer": tr, "rectifier": rect,
            "buck_conduction": buck_c, "buck_switching": buck_s, "terminal_w": P_term}


def chain_loss_w(p, p_dfig_pu, omega_pu=None):
    """Sum of every component loss (W) between the shaft power ``p_dfig_pu`` and the stack."""
    b = loss_breakdown_w(p, p_dfig_pu, omega_pu)
    return sum(v for k, v in b.items() if k != "terminal_w")


_GRID = np.linspace(0.05, 1.0, 96)


def chain_loss_coefficients(p) -> tuple[float, float, float]:
    """``(c0, c1, c2)`` of the quadratic in ``p_dfig`` (pu) closest to the component losses
    along the tracking curve (least squares over 0.05-1 pu, each coefficient >= 0)."""
    from scipy.optimize import nnls

    y = chain_loss_w(p, _GRID) / p.P_base
    A = np.vstack([np.ones_like(_GRID), _GRID, _GRID ** 2]).T
    coef, _ = nnls(A, y)
    return float(coef[0]), float(coef[1]), float(coef[2])


def reduction_error_pu(p) -> float:
    """Largest difference (pu) between the component losses and their quadratic, 0.05-1 pu."""
    lo = p.losses
    y = chain_loss_w(p, _GRID) / p.P_base
    return float(np.max(np.abs(y - (lo.c0 + lo.c1 * _GRID + lo.c2 * _GRID ** 2))))
