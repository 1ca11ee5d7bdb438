"""Control laws shared by both fidelities' closed loops (continuous time, CasADi).

:func:`central_laws` declares, on a component's :class:`~swse_opt.components.base.Signals`, the
MSC power reference (the eq. (8) ramp-limited MPPT power in N-mode, capped with mode switching at
what the stack absorbs at its rating, :func:`~swse_opt.steady.modes.n_mode_cap_pu`; the P-U droop
of eqs. (17)-(18) in E-mode), the pitch PI on overspeed with back-calculation anti-windup, the IPBC N-mode
``u_dc2`` voltage PI (with the AEL-rating duty cap) and E-mode power-current PI with the
selector of paper Fig. 7 and bumpless transfer, the electrolyzer power command and the hydrogen
and DFIG-energy integrals. The fidelity supplies the DFIG power and the bus voltage the laws
act on (reduced: the power-loop state and ``u_dc2 / U_b``; full: the line-side power of Fig. 4
block (3) and the PLL-measured bus voltage).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..components.base import Signals
from ..components.electrolyzer import stack_current_for_power
from ..components.pitch_schedule import pitch_schedule
from ..components.rectifier import dc_per_ac
from ..params import SystemParams
from ..steady.droop_line import droop_anchor_pu, droop_slope_pu
from ..steady.modes import n_mode_cap_pu, ramp_limit_pu_s

__all__ = ["CentralLaws", "central_laws", "T_AW", "TAU_RAMP", "clip", "smoothstep",
           "piecewise_linear", "pitch_gains", "schedule_knots", "pitch_aw_target", "OMEGA_BRAKE_EPS",
           "P_GATE_OFF", "P_CLIP_MARGIN", "ANCHOR_SEPARATION", "droop_anchor_tau_s"]

T_AW = 0.05      # s, anti-windup back-calculation time constant of every PI
TAU_RAMP = 0.01  # s, time constant of the ramp limiter's tracking (tanh-smoothed rate limit)
OMEGA_BRAKE_EPS = 0.005  # pu, speed over which the brake's torque reverses (tanh smoothing)
GAIN_KNOT_TOL = 0.01     # -, the closed loop's gain schedule reproduces the table to 1 % of its max
P_GATE_OFF = 2e-3        # pu, electrolyzer power command below which an off IPBC blocks its gates
ANCHOR_SEPARATION = 5.0  # the droop anchor's glide is this many times slower than the droop's
                         # own voltage loop (the inner/outer separation of the converter loops)
P_CLIP_MARGIN = 1e-6     # pu, the MSC clip sits this far above the tracking maximum: a point on
                         # the capped tracking curve is then not on the clip's kink (steady solve)


def smoothstep(x, lo, hi):
    """C1 step from 0 (x <= lo) to 1 (x >= hi)."""
    s = clip((x - lo) / (hi - lo), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def piecewise_linear(x, grid, values):
    """``np.interp(x, grid, values)`` (held beyond the ends) as plain CasADi operations, a sum of
    hinges (cheaper inside the RK4 map than an interpolant call)."""
    grid, values = np.asarray(grid, float), np.asarray(values, float)
    slopes = np.diff(values) / np.diff(grid)
    out = values[0] + slopes[0] * clip(x - grid[0], 0.0, grid[-1] - grid[0])
    for k in range(1, slopes.size):
        ds = slopes[k] - slopes[k - 1]
        if abs(ds) > 1e-12:
            out += ds * clip(x - grid[k], 0.0, grid[-1] - grid[k])
    return out


def pitch_gains(p: SystemParams, beta):
    """The pitch PI's scheduled gains ``(kp, ki)`` (deg/pu, deg/(pu s)) at the measured pitch
    ``beta`` (deg): the pole-placement schedule of
    :func:`swse_opt.components.pitch_schedule.pitch_schedule`, linear between the fewest of its
    points that reproduce it to :data:`GAIN_KNOT_TOL` (:func:`schedule_knots`), held beyond
    its ends."""
    s = pitch_schedule(p)
    idx = schedule_knots(s.beta_deg, (s.kp, s.ki))
    if idx.size < 2:
        return s.kp[0] + 0.0 * beta, s.ki[0] + 0.0 * beta
    knots = s.beta_deg[idx]
    return piecewise_linear(beta, knots, s.kp[idx]), piecewise_linear(beta, knots, s.ki[idx])


def schedule_knots(x, tables, tol: float | None = None) -> np.ndarray:
    """Indices of the fewest points of ``x`` (increasing) whose linear interpolation reproduces
    every table in ``tables`` at all points to ``tol`` (relative to the table's largest value;
    default :data:`GAIN_KNOT_TOL`): greedy insertion of the worst point."""
    tol = GAIN_KNOT_TOL if tol is None else tol
    x = np.asarray(x, float)
    tabs = [np.asarray(t, float) for t in tables]
    keep = {0, x.size - 1}
    while True:
        idx = np.array(sorted(keep))
        worst, at = 0.0, -1
        for t in tabs:
            err = np.abs(np.interp(x, x[idx], t[idx]) - t) / max(np.max(np.abs(t)), 1e-12)
            k = int(np.argmax(err))
            if err[k] > worst:
                worst, at = float(err[k]), k
        if worst <= tol or at in keep:
            return idx
        keep.add(at)


def pitch_aw_target(t, beta, beta_pi):
    """The pitch the servo can reach from ``beta`` in the present sample's direction: the PI's
    position-clipped output ``beta_pi`` (deg) limited to ``beta +- pitch_rate_max pitch_tau``.

    The servo ``dbeta/dt = clip((ref - beta) / tau, -rate, rate)`` is rate-limited exactly when
    ``|ref - beta| > rate tau``; back-calculating the integrator onto this target unwinds it
    while the servo runs at its rate limit (the integrator then follows the pitch the blade
    actually has) and leaves the linear loop untouched (the target equals ``beta_pi`` there).
    """
    reach = t.pitch_rate_max * t.pitch_tau
    return clip(beta_pi, beta - reach, beta + reach)


def droop_anchor_tau_s(p: SystemParams) -> float:
    """Time constant (s) of the droop anchor's glide from the N-mode voltage to ``U_target``.

    The E-mode droop closes a voltage loop through the MSC's power lag ``tau_P`` and the DC
    node, whose time constant on the droop's slope ``m`` (pu/pu) is
    ``tau_u = C_in U_b^2 / (|m| P_base)``; the anchor is that loop's reference, filtered
    :data:`ANCHOR_SEPARATION` times slower than ``tau_P + tau_u`` so the bus follows it without
    overshoot (paper set: 0.11 s).
    """
    U_b = dc_per_ac(p.rectifier.form) * p.grid.U_rated
    tau_u = p.buck.C_in * U_b ** 2 / (abs(droop_slope_pu(p)) * p.P_base)
    return ANCHOR_SEPARATION * (p.dfig.tau_P + tau_u)


def clip(x, lo, hi):
    """``min(max(x, lo), hi)`` for CasADi expressions."""
    return ca.fmin(ca.fmax(x, lo), hi)


@dataclass(frozen=True)
class CentralLaws:
    """What :func:`central_laws` declared.

    Attributes
    ----------
    states : tuple of str
        ``p_rl, x_pitch, x_v, x_i, p_cmd, u_anchor, h2, e_dfig``.
    inputs : tuple of str
        Plant signals and supervisory inputs the laws read.
    ode : dict
        Derivatives of ``states``.
    y : dict
        ``beta_ref, d, p_ref_pu, p_ael_pu, p_mech_pu, p_mppt_pu, h2_kg, u_dc2_V, omega_pu``.
    p_ref : casadi.SX
        MSC power reference (pu).
    p_noload : casadi.SX
        No-load chain loss ``c0 (u_dc2 / U_b)^2`` (pu), a DC-node conductance.
    """

    states: tuple
    inputs: tuple
    ode: dict
    y: dict
    p_ref: ca.SX
    p_noload: ca.SX


def central_laws(p: SystemParams, sig: Signals, p_dfig, u_ac) -> CentralLaws:
    """Declare the shared control laws on ``sig`` (module doc).

    Parameters
    ----------
    p : SystemParams
    sig : Signals
        The factory of the component being built (the laws' states and inputs are added).
    p_dfig : casadi.SX
        DFIG output power the laws see (pu).
    u_ac : casadi.SX or None
        AC bus voltage the droop acts on (pu); None: ``u_dc2 / U_b``.
    """
    c = p.control
    p_rl = sig("p_rl", "pu", "ramp-limited MSC reference")
    x_p = sig("x_pitch", "deg", "pitch PI integrator")
    x_v = sig("x_v", "-", "IPBC voltage PI integrator (duty)")
    x_i = sig("x_i", "-", "IPBC current PI integrator (duty)")
    p_cmd = sig("p_cmd", "pu", "electrolyzer power command (filtered E-mode reference)")
    u_anc = sig("u_anchor", "pu", "voltage anchor of the E-mode droop line")
    h2 = sig("h2", "kg", "hydrogen produced")
    sig("e_dfig", "pu*s", "DFIG energy")
    w = sig("omega", "pu", "generator speed")
    p_mppt = sig("p_mppt", "pu", "MPPT power at the measured speed")
    P_m = sig("P_m", "W", "aerodynamic power")
    u_dc2 = sig("u_dc2", "V", "rectifier DC voltage")
    i_stack = sig("i_stack", "A", "electrolyzer current")
    u_stack = sig("u_stack", "V", "electrolyzer voltage")
    p_ael = sig("p_ael", "W", "electrolyzer power")
    mdot = sig("mdot_h2", "kg/s", "hydrogen rate")
    mode_e = sig("mode_e", "-", "1 in E-mode")
    ael_on = sig("ael_on", "-", "1 when the electrolyzer is connected")
    dfig_on = sig("dfig_on", "-", "0 after a trip")
    ramp_on = sig("ramp_on", "-", "1 when the eq. (8) ramp limit is enforced")
    p_ref_ael = sig("p_ael_ref", "pu", "E-mode electrolyzer power reference")
    beta_ext = sig("beta_ext", "deg", "minimum pitch: scheduler request or feathering ramp")
    beta = sig("beta", "deg", "pitch angle")
    brake_on = sig("brake_on", "-", "1 when the parking brake is applied")
    p_max = sig("p_dfig_max", "pu", "upper limit of the MSC reference (soft start, N-mode cap)")
    v_w = sig("v_wind", "m/s", "hub wind (the nacelle anemometer)")

    U_b = dc_per_ac(p.rectifier.form) * p.grid.U_rated
    n_ph = p.buck.groups * p.buck.phases_per_group
    R_eq = p.buck.R_L / n_ph
    e = p.electrolyzer
    I_rated = float(stack_current_for_power(e, e.P_rated))
    u_rated_stack = e.P_rated / I_rated
    u_dc_safe = ca.fmax(u_dc2, 1.0)

    # --- MSC reference: ramp-limited MPPT (N) or droop (E)
    delta = ramp_limit_pu_s(p)
    # N-mode: the MPPT power through the eq. (8) rate limiter; E-mode: the limiter state follows
    # the DFIG power freely, so a return to N-mode starts from the power actually delivered.
    # With a stack that absorbs less than the turbine delivers (n_mode_cap_pu), the supervisor
    # lowers p_dfig_max in N-mode to the stack's rating through the chain losses: the limiter
    # tracks the capped MPPT power (it does not wind up above what it may deliver)
    target_n = p_mppt if n_mode_cap_pu(p) is None else ca.fmin(p_mppt, p_max)
    err = target_n - p_rl
    dp_n = ramp_on * delta * ca.tanh(err / (delta * TAU_RAMP)) + (1 - ramp_on) * err / TAU_RAMP
    dp_rl = (1 - mode_e) * dp_n + mode_e * (p_dfig - p_rl) / TAU_RAMP
    if u_ac is None:
        u_ac = u_dc2 / U_b
    # E-mode droop, eqs. (17)-(18), with a bumpless anchor: in N-mode the line's voltage anchor
    # follows the bus (the IPBC holds it at U_rated), so at the N -> E sample the droop gives the
    # anchor power P0 of the stack's reference at the voltage the bus has, not P0 plus the slope
    # times (U_target - U_rated); in E-mode the anchor glides to U_target (droop_anchor_tau_s).
    # Evaluated at the N-mode voltage, a stop from P_min doubled the DFIG's reference at the stop
    # sample and lifted U_ac above U_max
    p0, u_target = droop_anchor_pu(p, p_ref_ael * ael_on)
    p_droop = p0 + droop_slope_pu(p) * (u_ac - u_anc)
    du_anc = (mode_e * (u_target - u_anc) / droop_anchor_tau_s(p)
              + (1 - mode_e) * (u_ac - u_anc) / TAU_RAMP)
    p_ref = dfig_on * clip((1 - mode_e) * p_rl + mode_e * p_droop, 0.0,
                           ca.fmin(p.turbine.P_track_max + P_CLIP_MARGIN, p_max))
    p_noload = p.losses.c0 * (u_dc2 / U_b) ** 2

    # --- pitch PI on overspeed (speed limit omega_C): gains scheduled on the measured pitch by
    # pole placement (:mod:`swse_opt.components.pitch_schedule`); back-calculation anti-windup onto
    # what the rate- and position-limited servo can reach (:func:`pitch_aw_target`)
    t = p.turbine
    e_w = w - t.omega_C
    kp_b, ki_b = pitch_gains(p, beta)
    beta_u = kp_b * e_w + x_p
    beta_pi = clip(beta_u, t.pitch_min, t.pitch_max)
    beta_ref = ca.fmin(ca.fmax(beta_pi, beta_ext), t.pitch_max)
    # back-calculation keeps beta_u just below fine pitch while omega < omega_C, so the pitch
    # starts moving as the rotor approaches the limit, and on the servo's reach while it runs
    # at its rate limit, so the integrator does not wind up during a gust
    # (while the supervisor's floor beta_ext commands the pitch, this tracks the pitch the floor
    # gives: the PI takes over bumplessly when the floor comes down)
    dx_p = ki_b * e_w + (pitch_aw_target(t, beta, beta_pi) - beta_u) / T_AW

    # --- IPBC: voltage PI (N), power-current PI (E / off), selector, AEL-rating duty cap
    e_v = u_dc2 - U_b
    d_v = c.v_kp * e_v + x_v
    d_cap = (u_rated_stack + R_eq * I_rated) / u_dc_safe
    d_vc = ca.fmin(d_v, d_cap)
    # the E-mode power command follows its reference with the MSC power-loop lag, so that a
    # step of the reference (a start, a stop) moves electrolyzer and DFIG power together and the
    # small DC-node storage does not absorb the mismatch
    dp_cmd = (ael_on * p_ref_ael - p_cmd) / p.dfig.tau_P
    i_ref = p_cmd * p.P_base / ca.fmax(u_stack, 1.0)
    e_i = i_ref - i_stack
    d_i = (u_stack + R_eq * i_stack) / u_dc_safe + c.i_kp * e_i + x_i
    sel_i = ca.fmax(mode_e, 1 - ael_on)
    # an off electrolyzer's command decays to zero, then the IPBC's gates block
    gate = ca.fmax(ael_on, smoothstep(p_cmd, 0.0, P_GATE_OFF))
    d_sel = clip(sel_i * d_i + (1 - sel_i) * d_vc, p.buck.d_min, p.buck.d_max)
    d = clip(gate * d_sel, p.buck.d_min, p.buck.d_max)
    T_brake = brake_on * p.envelope.T_brake * ca.tanh(w / OMEGA_BRAKE_EPS)
    # back-calculation on the selected duty before the gate: while the gates block, the PIs
    # track the duty that would hold the stack at zero current, so a reconnection is bumpless
    # (tracking the blocked d = 0 wound the voltage PI to zero and the DC node overshot)
    # while the gates block, the current PI's integrator is also bled to zero: its duty is then
    # the feedforward alone, which holds the stack at its zero-current voltage, so a start begins
    # at zero current. Without the bleed the integrator is undetermined while blocked (the
    # back-calculation of both PIs onto one duty leaves a free direction): it kept whatever the
    # steady-state solver or the last stop left (+0.40 at the start of a low-wind run), and the
    # first sample of a start drew 1.3 times the stack's rated current out of the DC node
    # (U_ac 0.41 pu, then 1.51 pu and an overvoltage trip)
    dx_v = c.v_ki * e_v + (d_sel - d_v) / T_AW
    dx_i = c.i_ki * e_i + (d_sel - d_i) / T_AW - (1 - gate) * x_i / T_AW

    ode = {"p_rl": dp_rl, "x_pitch": dx_p, "x_v": dx_v, "x_i": dx_i, "p_cmd": dp_cmd,
           "u_anchor": du_anc, "h2": mdot, "e_dfig": p_dfig}
    y = {"beta_ref": beta_ref, "d": d, "p_ref_pu": p_ref, "p_ael_pu": p_ael / p.P_base,
         "p_mech_pu": P_m / p.P_base, "p_mppt_pu": p_mppt, "h2_kg": h2, "u_dc2_V": u_dc2,
         "omega_pu": w, "T_brake": T_brake, "pitch_kp": kp_b, "pitch_ki": ki_b,
         "v_wind_mps": v_w}
    for name, unit, label in (
            ("beta_ref", "deg", "pitch reference"), ("d", "-", "IPBC duty"),
            ("p_ael_pu", "pu", "electrolyzer power"), ("p_mech_pu", "pu", "aerodynamic power"),
            ("p_mppt_pu", "pu", "MPPT power"), ("p_ref_pu", "pu", "MSC power reference"),
            ("h2_kg", "kg", "hydrogen produced"), ("u_dc2_V", "V", "rectifier DC voltage"),
            ("omega_pu", "pu", "generator speed"), ("T_brake", "N*m", "parking-brake torque"),
            ("pitch_kp", "deg/pu", "pitch PI proportional gain (scheduled)"),
            ("pitch_ki", "deg/(pu*s)", "pitch PI integral gain (scheduled)"),
            ("v_wind_mps", "m/s", "hub wind")):
        sig.describe(name, unit, label)
    states = ("p_rl", "x_pitch", "x_v", "x_i", "p_cmd", "u_anchor", "h2", "e_dfig")
    inputs = ("omega", "p_mppt", "P_m", "u_dc2", "i_stack", "u_stack", "p_ael", "mdot_h2",
              "mode_e", "ael_on", "dfig_on", "ramp_on", "p_ael_ref", "beta_ext", "beta",
              "brake_on", "p_dfig_max", "v_wind")
    return CentralLaws(states, inputs, ode, y, p_ref, p_noload)

