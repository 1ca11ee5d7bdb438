"""Interleaved parallel buck converter (the paper's 16-IPBC), averaged CCM model.

Per phase k (averaged model, Erickson & Maksimovic, Fundamentals of Power Electronics): ``L di_k/dt = d_k u_in - u_o - R_L i_k``; input node (the paper's
``u_dc2``): ``C_in du_in/dt = i_rect - sum_k d_k i_k``. The 16-IPBC is ``groups`` x
``phases_per_group`` phases (4 x 4). The phases of one group share one duty, so the group is lumped
into one inductor of ``L_phase / n`` and ``R_L / n`` (n = phases per group) carrying the group
current ``i_g = sum of its phase currents``; with one common duty the whole converter obeys
``(L/N) di/dt = d u_in - u_o - (R_L/N) i`` (N = all phases).

The load is taken as an input voltage ``u_stack`` (the electrolyzer terminal voltage), not as an
internal ``E + R i``: the output current is a state, so the electrolyzer component (current in,
voltage out, :func:`swse_opt.components.electrolyzer.ael_model`) closes the loop without an
algebraic loop and works with both U-I models. A fixed linear load ``E + R i`` can be requested
with ``load=(E, R)`` for stand-alone use (plant for tuning, ``G_id``).
Averaged over a switching period. The freewheeling diode (and the switch) conduct one way only, so
the inductor current cannot reverse: with ``diode=True`` (the default) the electrolyzer cannot feed
the DC node. In the averaged model this is a smooth one-way clamp of the current's rate of fall::

    di/dt = smax(v / L, -i / TAU_BLOCK),   v = d u_in - u_o - R i,
    smax(a, b) = a + h(b - a),  h(x) = 0 (x <= -e), (x + e)^2 / (4 e) (|x| < e), x (x >= e)

with ``e = EPS_BLOCK`` (a C1 maximum, exact outside the band). While the current is above zero
the second branch is far below the first and the CCM equation holds exactly; when the voltage
would drive it negative the current decays to zero with ``TAU_BLOCK`` and stays there (exactly 0
in steady state), as a buck in discontinuous conduction does. ``TAU_BLOCK = 0.5 ms`` keeps the classical RK4 step of
1 ms positive (amplification 1/3 per step on the decay), so ``i >= 0`` holds in the integrated
trajectory too. The clamp adds the power ``p_block = i (L di/dt - v)`` (an output; a real buck
reaches zero current sooner), at most about ``(TAU_BLOCK u_o)^2 / (2 L)`` per turn-off, 30 J per
group for the default set; energy balances count it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError
from .base import Component, Signals

__all__ = ["output_voltage", "input_current", "clip_duty", "phase_ripple", "ipbc_model"]

_SYMBOLIC = (ca.SX, ca.MX)
TAU_BLOCK = 5e-4   # s, decay time constant of a blocked inductor current
EPS_BLOCK = 1e4    # A/s, smoothing of the one-way clamp


def _block_correction(rate, i, tau: float = TAU_BLOCK, eps: float = EPS_BLOCK):
    """``smax(rate, -i/tau) - rate`` (A/s, >= 0): what the diode's blocking adds to the
    inductor current's CCM rate ``rate`` (A/s)."""
    x = -i / tau - rate
    return ca.if_else(x <= -eps, 0.0, ca.if_else(x >= eps, x, (x + eps) ** 2 / (4.0 * eps)))


def output_voltage(d, u_in):
    """Static buck relation ``u_out = d u_in``, eq. (5).

    Parameters
    ----------
    d : float, ndarray or casadi.SX
        Duty cycle (-).
    u_in : float, ndarray or casadi.SX
        Input voltage (V).

    Returns
    -------
    same type as input
        Averaged output voltage (V).
    """
    return d * u_in


def input_current(d, i_out):
    """Static buck input current ``i_in = d i_out`` (lossless).

    Parameters
    ----------
    d : float, ndarray or casadi.SX
        Duty cycle (-).
    i_out : float, ndarray or casadi.SX
        Output (inductor) current (A).

    Returns
    -------
    same type as input
        Averaged input current (A).
    """
    return d * i_out


def clip_duty(d, d_min: float, d_max: float, smooth: float = 0.0):
    """Limit a duty cycle to ``[d_min, d_max]``.

    Parameters
    ----------
    d : float, ndarray or casadi.SX
        Commanded duty cycle (-).
    d_min, d_max : float
        Limits (-), ``d_min < d_max``.
    smooth : float, optional
        0 (default): hard clip (``fmin``/``fmax``; exact, but its derivative jumps at the limits).
        ``> 0``: smooth saturation
        ``d_min + g(d - d_min) - g(d - d_max)``, ``g(x) = (x + sqrt(x^2 + smooth^2)) / 2``. It is
        infinitely differentiable, strictly increasing, stays strictly inside ``(d_min, d_max)``,
        deviates from ``d`` by at most ``smooth / 2`` (at the limits) and by about
        ``smooth^2 / (4 distance)`` inside the band.

    Returns
    -------
    same type as input
        The limited duty cycle (-).
    """
    if not d_min < d_max:
        raise InputError(f"d_min = {d_min} must be below d_max = {d_max}")
    if smooth < 0:
        raise InputError(f"smooth must be >= 0, got {smooth}")
    sym = isinstance(d, _SYMBOLIC)
    if smooth == 0.0:
        return ca.fmax(ca.fmin(d, d_max), d_min) if sym else np.clip(d, d_min, d_max)
    sqrt = ca.sqrt if sym else np.sqrt

    def g(x):
        return 0.5 * (x + sqrt(x * x + smooth * smooth))

    return d_min + g(d - d_min) - g(d - d_max)


def phase_ripple(u_o, d, L, f_sw):
    """Peak-to-peak inductor current ripple of one buck phase in CCM.

    ``Delta i_L = u_o (1 - d) / (L f_sw)`` (textbook buck ripple).

    Parameters
    ----------
    u_o : float or ndarray
        Output voltage (V).
    d : float or ndarray
        Duty cycle (-).
    L : float
        Phase inductance (H).
    f_sw : float
        Switching frequency (Hz).

    Returns
    -------
    float or ndarray
        Peak-to-peak ripple (A).
    """
    return u_o * (1.0 - d) / (L * f_sw)


def ipbc_model(buck_params, per_group: bool = True, common_duty: bool = False,
               load=None, smooth_duty: float = 0.0, diode: bool = True) -> Component:
    """Averaged interleaved buck with its input capacitor.

    Parameters
    ----------
    buck_params : swse_opt.params.BuckParams
        Group/phase counts, ``L_phase`` (H), ``R_L`` (ohm), ``C_in`` (F), duty limits.
    per_group : bool, optional
        True (default): one inductor-current state per group, ``i_L1 .. i_L<groups>`` (A), each
        with ``L_phase/n``, ``R_L/n``. False: a single lumped state ``i_L`` (A) with
        ``L_phase/N``, ``R_L/N`` and a single duty ``d``.
    common_duty : bool, optional
        With ``per_group``: one duty input ``d`` for all groups instead of ``d_1 .. d_<groups>``.
    load : None or (float, float), optional
        None (default): the load voltage is the input ``u_stack`` (V). ``(E, R)``: internal linear
        load ``u_stack = E + R i_stack`` (V, ohm); then ``u_stack`` is an output.
    smooth_duty : float, optional
        Passed to :func:`clip_duty` as ``smooth`` (0 = hard clip).
    diode : bool, optional
        True (default): one-way inductor currents (module doc); False: the CCM equations alone
        (the current may reverse).

    Returns
    -------
    Component
        States ``u_dc2`` (V) and the inductor currents (A). Inputs: duties (-), ``i_rect`` (A,
        current into the input node), ``u_stack`` (V, unless ``load`` is given). Outputs:
        ``i_stack`` (A, total output current), ``i_in`` (A, ``sum d_k i_k``), ``p_in`` (W,
        ``u_dc2 i_in``), ``p_out`` (W, ``u_stack i_stack``), ``p_cond`` (W, conduction loss
        ``sum R i^2``), ``p_block`` (W, power added by the one-way clamp, module doc),
        ``u_stack`` (V, only with ``load``) and ``d_eff`` or ``d_eff_<g>`` (-, the limited duty
        of each duty input).
    """
    bp = buck_params
    sig = Signals()
    u_dc2 = sig("u_dc2", "V", "IPBC input (rectifier DC) voltage")
    if per_group:
        n_par, tags = bp.phases_per_group, [str(g + 1) for g in range(bp.groups)]
        i_l = [sig(f"i_L{t}", "A", f"inductor current of group {t}") for t in tags]
    else:
        n_par, tags = bp.groups * bp.phases_per_group, [""]
        i_l = [sig("i_L", "A", "total inductor current")]
    L_eq, R_eq = bp.L_phase / n_par, bp.R_L / n_par
    if common_duty or not per_group:
        d_names = ["d"]
        sig("d", "-", "duty cycle command")
    else:
        d_names = [f"d_{t}" for t in tags]
        for t in tags:
            sig(f"d_{t}", "-", f"duty cycle command of group {t}")
    i_rect = sig("i_rect", "A", "rectifier DC current into the input node")
    i_stack = sum(i_l[1:], i_l[0])
    if load is None:
        u_stack = sig("u_stack", "V", "load (electrolyzer) terminal voltage")
        u_names = ["u_stack"]
    else:
        E, R = load
        u_stack = E + R * i_stack
        u_names = []
        sig.describe("u_stack", "V", "load voltage E + R i_stack")
    d_lim = {n: clip_duty(sig.sym[n], bp.d_min, bp.d_max, smooth_duty) for n in d_names}
    d_eff = [d_lim[n] for n in d_names] * (len(i_l) // len(d_names))
    i_in = sum((d * i for d, i in zip(d_eff, i_l, strict=True)), ca.SX(0))
    ode = {"u_dc2": (i_rect - i_in) / bp.C_in}
    p_cond, p_block = ca.SX(0), ca.SX(0)
    for name, d, i in zip([f"i_L{t}" for t in tags], d_eff, i_l, strict=True):
        v_l = d * u_dc2 - u_stack - R_eq * i
        corr = _block_correction(v_l / L_eq, i) if diode else 0.0
        ode[name] = v_l / L_eq + corr
        p_cond += R_eq * i * i
        p_block += L_eq * i * corr
    y = {"i_stack": i_stack, "i_in": i_in, "p_in": u_dc2 * i_in, "p_out": u_stack * i_stack,
         "p_cond": p_cond, "p_block": p_block}
    if load is not None:
        y["u_stack"] = u_stack
    for n, d in d_lim.items():
        y[n.replace("d", "d_eff", 1)] = d
        sig.describe(n.replace("d", "d_eff", 1), "-", f"limited duty cycle ({n})")
    sig.describe("i_stack", "A", "total IPBC output current")
    sig.describe("i_in", "A", "IPBC input current")
    sig.describe("p_in", "W", "IPBC input power")
    sig.describe("p_out", "W", "IPBC output power")
    sig.describe("p_cond", "W", "IPBC conduction loss")
    sig.describe("p_block", "W", "power added by the one-way current clamp")
    return Component.build("ipbc", sig, x=tuple(ode), u=(*d_names, "i_rect", *u_names),
                           ode=ode, y=y)
