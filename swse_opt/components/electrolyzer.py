"""Alkaline electrolyzer (AEL) stack: U-I models, Faraday efficiency and hydrogen production.

Two U-I models (``ElectrolyzerParams.model``):

* ``"paper"``: reverse voltage source plus internal resistance, ``u = E_rev + R_int i`` (paper
  sec. II-F);
* ``"ulleberg"``: the empirical cell voltage of Ulleberg (2003, Int. J. Hydrogen Energy 28, 21-33), times the
  number of series cells.

Hydrogen: ``ndot_H2 = eta_F n_cells I / (2 F)`` (two electrons per molecule), with the Ulleberg
Faraday-efficiency fit. Ramp, minimum-load and on/off limits are not part of this component.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError, ParameterError
from .base import Component, Signals

__all__ = [
    "F", "M_H2", "R_GAS", "V_M_NORMAL", "KWH_PER_KG_PER_V",
    "stack_voltage_paper", "current_for_power_paper", "cell_voltage_ulleberg",
    "faraday_efficiency", "h2_rate_kg_s", "h2_rate_nm3_h", "specific_energy_kwh_per_kg",
    "ael_model", "stack_current_for_power", "linearise_ulleberg",
]

F = 96485.33212
"""Faraday constant (C/mol), exact since the 2019 SI redefinition."""
M_H2 = 2.01588e-3
"""Molar mass of H2 (kg/mol)."""
R_GAS = 8.314462618
"""Molar gas constant (J/(mol K))."""
V_M_NORMAL = R_GAS * 273.15 / 101325.0
"""Ideal-gas molar volume at 0 degC, 1 atm (m^3/mol) = 22.414 L/mol, defines the Nm^3."""
KWH_PER_KG_PER_V = 2.0 * F / M_H2 / 3.6e6
"""Electric energy per kg of H2 per volt of cell voltage (kWh/(kg V)) = 26.59 (= kAh/kg)."""

_SYMBOLIC = (ca.SX, ca.MX)


def _num(x):
    """Numeric input as float (scalar) or ndarray; symbolic input unchanged."""
    if isinstance(x, _SYMBOLIC):
        return x
    return np.asarray(x.full() if isinstance(x, ca.DM) else x, dtype=float)


def _out(x):
    return float(x) if isinstance(x, np.ndarray) and x.ndim == 0 else x


def stack_voltage_paper(i, E_rev, R_int):
    """Stack voltage of the paper's model, ``u = E_rev + R_int i``.

    Parameters
    ----------
    i : float, ndarray or casadi.SX
        Stack current (A).
    E_rev : float
        Reverse (back-EMF) voltage of the stack (V).
    R_int : float
        Internal resistance of the stack (ohm).

    Returns
    -------
    same type as input
        Stack voltage (V).
    """
    return E_rev + R_int * i


def current_for_power_paper(P, E_rev, R_int):
    """Stack current that draws power ``P`` in the paper's model (closed form).

    Positive root of ``R_int i^2 + E_rev i - P = 0``, written as
    ``i = 2 P / (E_rev + sqrt(E_rev^2 + 4 R_int P))`` (no cancellation for small ``R_int``).

    Parameters
    ----------
    P : float, ndarray or casadi.SX
        Stack DC power (W), ``P >= -E_rev^2 / (4 R_int)``.
    E_rev : float
        Reverse voltage (V).
    R_int : float
        Internal resistance (ohm).

    Returns
    -------
    same type as input
        Stack current (A).
    """
    sqrt = ca.sqrt if isinstance(P, _SYMBOLIC) else np.sqrt
    return 2.0 * P / (E_rev + sqrt(E_rev * E_rev + 4.0 * R_int * P))


def _activation(coeffs, T_C):
    """``t1 + t2/T + t3/T^2`` (m^2/A), T in degC."""
    return coeffs.t1 + coeffs.t2 / T_C + coeffs.t3 / (T_C * T_C)


def cell_voltage_ulleberg(i_A_per_m2, T_C, coeffs):
    """Ulleberg (2003) empirical alkaline cell voltage.

    ``U = U_rev + (r1 + r2 T) i + s log10(1 + (t1 + t2/T + t3/T^2) i)``, T in degC, i in A/m^2.

    The sign and magnitude of ``t1`` are ambiguous in the literature (transcriptions of Ulleberg 2003): the
    paper's table value -1.002 m^2/A makes the log argument negative above about 20 degC, public
    implementations use +1.002 or -0.1002. The toolkit's default parameter set uses -0.1002 for
    its plausible temperature trend (80 degC: 1.51 V at 0.05 A/cm^2, 1.89 V at 0.4 A/cm^2); this
    choice is unconfirmed.

    Parameters
    ----------
    i_A_per_m2 : float, ndarray or casadi.SX
        Current density (A/m^2).
    T_C : float, ndarray or casadi.SX
        Cell temperature (degC, > 0: the fit divides by T in degC).
    coeffs : swse_opt.params.UllebergParams
        ``U_rev`` (V), ``r1`` (ohm m^2), ``r2`` (ohm m^2/degC), ``s`` (V), ``t1`` (m^2/A),
        ``t2`` (m^2 degC/A), ``t3`` (m^2 degC^2/A).

    Returns
    -------
    same type as input
        Cell voltage (V).

    Raises
    ------
    ValueError
        For numeric input when ``T_C <= 0`` or the log argument is ``<= 0``; the message gives the
        argument, current density, temperature and ``t1``.
    """
    c = coeffs
    if isinstance(i_A_per_m2, _SYMBOLIC) or isinstance(T_C, _SYMBOLIC):
        arg = 1.0 + _activation(c, T_C) * i_A_per_m2
        return c.U_rev + (c.r1 + c.r2 * T_C) * i_A_per_m2 + c.s * ca.log10(arg)
    i, T = _num(i_A_per_m2), _num(T_C)
    if np.any(T <= 0):
        raise ParameterError(f"Ulleberg cell voltage needs T > 0 degC (t2/T, t3/T^2), got T = {T}")
    arg = 1.0 + _activation(c, T) * i
    if np.any(arg <= 0):
        k = np.argmin(arg) if arg.ndim else ()
        i_k = np.broadcast_to(i, arg.shape)[k]
        T_k = np.broadcast_to(T, arg.shape)[k]
        raise ParameterError(
            f"Ulleberg log argument 1 + (t1 + t2/T + t3/T^2) i = {float(arg[k]):.6g} <= 0 at "
            f"i = {float(i_k):.6g} A/m^2, T = {float(T_k):.6g} degC with t1 = {c.t1} m^2/A "
            "(the sign of t1 is ambiguous in transcriptions of Ulleberg 2003)")
    return _out(c.U_rev + (c.r1 + c.r2 * T) * i + c.s * np.log10(arg))


def faraday_efficiency(i_A_per_m2, coeffs):
    """Ulleberg Faraday efficiency ``eta_F = i^2 / (f1 + i^2) f2``, i in mA/cm^2.

    Parameters
    ----------
    i_A_per_m2 : float, ndarray or casadi.SX
        Current density (A/m^2); converted internally (1 A/m^2 = 0.1 mA/cm^2).
    coeffs : swse_opt.params.UllebergParams
        ``f1`` (mA^2/cm^4) and ``f2`` (-), fitted at the stack temperature.

    Returns
    -------
    same type as input
        Faraday efficiency (-), 0 at zero current, tending to ``f2``.
    """
    j = 0.1 * _num(i_A_per_m2)
    return _out(j * j / (coeffs.f1 + j * j) * coeffs.f2)


def h2_rate_kg_s(I_A, n_cells, eta_F=1.0):
    """Hydrogen mass flow of a stack, ``eta_F n_cells I M_H2 / (2 F)``.

    Parameters
    ----------
    I_A : float, ndarray or casadi.SX
        Stack current (A).
    n_cells : int
        Series cells.
    eta_F : float, ndarray or casadi.SX, optional
        Faraday efficiency (-).

    Returns
    -------
    same type as input
        H2 production (kg/s).
    """
    return eta_F * n_cells * I_A * (M_H2 / (2.0 * F))


def h2_rate_nm3_h(I_A, n_cells, eta_F=1.0):
    """Hydrogen volume flow (Nm^3/h; 0 degC, 1 atm, ideal gas; 1 kg = 11.12 Nm^3).

    Parameters and types as :func:`h2_rate_kg_s`: stack current ``I_A`` (A), ``n_cells`` series
    cells, Faraday efficiency ``eta_F`` (-).
    """
    return eta_F * n_cells * I_A / (2.0 * F) * V_M_NORMAL * 3600.0


def specific_energy_kwh_per_kg(u_cell, eta_F=1.0):
    """Electric energy per kg of H2 at cell voltage ``u_cell``: ``26.59 u_cell / eta_F``.

    Parameters
    ----------
    u_cell : float, ndarray or casadi.SX
        Cell voltage (V); for a stack pass ``u_stack / n_cells``.
    eta_F : float, ndarray or casadi.SX, optional
        Faraday efficiency (-).

    Returns
    -------
    same type as input
        Specific energy (kWh/kg) at the stack terminals (no rectifier, buck or balance of plant).
    """
    return KWH_PER_KG_PER_V * u_cell / eta_F


def ael_model(ael_params, faraday: bool = True) -> Component:
    """Electrolyzer stack as a stateless component: stack current in, voltage and H2 out.

    The current is an input because the inductor-current states live in the buck model
    (:func:`swse_opt.components.buck.ipbc_model`, output ``i_stack``).

    Parameters
    ----------
    ael_params : swse_opt.params.ElectrolyzerParams
        ``model`` selects ``"paper"`` (``E_rev + R_int i``) or ``"ulleberg"`` (cell voltage at
        ``T`` times ``n_cells``, current density ``i / A_cell``).
    faraday : bool, optional
        True (default): Ulleberg Faraday-efficiency fit (``ulleberg.f1``, ``f2``) for both U-I
        models; False: ``eta_F = 1``.

    Returns
    -------
    Component
        Input ``i_stack`` (A). Outputs ``u_stack`` (V), ``p_ael`` (W), ``j_cell`` (A/m^2),
        ``eta_F`` (-), ``mdot_h2`` (kg/s).

    Raises
    ------
    ValueError
        For the Ulleberg model when ``t1 + t2/T + t3/T^2 < 0`` at the stack temperature (the log
        argument would reach 0 at a finite current density).

    Notes
    -----
    In the Ulleberg model the log term uses ``max(j, 0)`` so that a negative averaged current (the
    averaged buck model allows it) gives a finite, linear voltage instead of NaN.
    """
    e = ael_params
    sig = Signals()
    i = sig("i_stack", "A", "stack current")
    j = i / e.A_cell
    if e.model == "paper":
        u = stack_voltage_paper(i, e.E_rev, e.R_int)
    else:
        c = e.ulleberg
        k = _activation(c, e.T)
        if k < 0:
            raise ParameterError(
                f"Ulleberg activation coefficient t1 + t2/T + t3/T^2 = {k:.6g} m^2/A < 0 at "
                f"T = {e.T} degC (t1 = {c.t1} m^2/A): the log argument reaches 0 at "
                f"{-1.0 / k:.6g} A/m^2 (the sign of t1 is ambiguous in transcriptions of Ulleberg 2003)")
        u_cell = c.U_rev + (c.r1 + c.r2 * e.T) * j + c.s * ca.log10(1.0 + k * ca.fmax(j, 0.0))
        u = e.n_cells * u_cell
    eta = faraday_efficiency(j, e.ulleberg) if faraday else ca.SX(1.0)
    y = {"u_stack": u, "p_ael": u * i, "j_cell": j, "eta_F": eta,
         "mdot_h2": h2_rate_kg_s(i, e.n_cells, eta)}
    for name, unit, label in (("u_stack", "V", "stack voltage"), ("p_ael", "W", "stack power"),
                              ("j_cell", "A/m^2", "cell current density"),
                              ("eta_F", "-", "Faraday efficiency"),
                              ("mdot_h2", "kg/s", "hydrogen production")):
        sig.describe(name, unit, label)
    return Component.build("ael", sig, u=("i_stack",), y=y)


def stack_current_for_power(ael_params, P_W):
    """Stack current that draws the DC power ``P_W`` with the selected U-I model.

    Parameters
    ----------
    ael_params : swse_opt.params.ElectrolyzerParams
        Stack parameters; ``model`` selects the U-I model.
    P_W : float or array_like
        Stack power (W), ``>= 0``.

    Returns
    -------
    float or ndarray
        Stack current (A): closed form for ``"paper"``, ``scipy.optimize.brentq`` on
        ``u(I) I = P`` for ``"ulleberg"`` (``u(I) I`` is increasing for ``I >= 0``).
    """
    from scipy.optimize import brentq

    e = ael_params
    P = _num(P_W)
    if np.any(P < 0) or not np.all(np.isfinite(P)):
        raise InputError(f"stack power must be finite and >= 0 W, got {P_W!r}")
    if e.model == "paper":
        return _out(current_for_power_paper(P, e.E_rev, e.R_int))

    def power(i_a):
        return e.n_cells * cell_voltage_ulleberg(i_a / e.A_cell, e.T, e.ulleberg) * i_a

    def solve(p):
        if p == 0.0:
            return 0.0
        hi = p / (e.n_cells * e.ulleberg.U_rev)
        while power(hi) < p:
            hi *= 2.0
        return brentq(lambda i_a: power(i_a) - p, 0.0, hi, xtol=1e-12, rtol=1e-14)

    return _out(np.vectorize(solve, otypes=[float])(P))


def linearise_ulleberg(coeffs, T, i_range, n_cells=1, A_cell=1.0, n=241):
    """Least-squares straight line ``U_cell = E + r i`` through the Ulleberg curve.

    Parameters
    ----------
    coeffs : swse_opt.params.UllebergParams
        Ulleberg coefficients.
    T : float
        Temperature (degC).
    i_range : (float, float)
        Current-density range of the fit (A/m^2), e.g. ``(600, 3000)``.
    n_cells : int, optional
        Series cells of the stack (1: per-cell result).
    A_cell : float, optional
        Cell area (m^2) (1: per-cell result in ohm m^2).
    n : int, optional
        Evenly spaced fit points.

    Returns
    -------
    E_stack : float
        ``n_cells E`` (V).
    R_stack : float
        ``n_cells r / A_cell`` (ohm; ohm m^2 for ``n_cells = 1, A_cell = 1``).
    """
    lo, hi = i_range
    if not 0 <= lo < hi:
        raise InputError(f"i_range must satisfy 0 <= lo < hi, got {i_range!r}")
    j = np.linspace(lo, hi, n)
    u = cell_voltage_ulleberg(j, T, coeffs)
    r, E = np.polyfit(j, u, 1)
    return float(n_cells * E), float(n_cells * r / A_cell)

