"""The reduced-fidelity closed-loop SWSE system (electromechanical time scale) as one CasADi ODE.

Composed by signal name (:func:`swse_opt.system.compose`) from the foundation's components:

* ``turbine`` (Cp aerodynamics, eq. 1 tracking curve), ``drivetrain`` (one- or two-mass),
  ``pitch`` (servo with range and rate limits);
* ``ipbc`` (16-IPBC, per-group inductor currents, input capacitor = the rectifier DC node
  ``u_dc2``), ``ael`` (stack U-I, Faraday efficiency, H2 rate);
* ``control`` (this module): the MSC as a power-controlled current source (first-order closed
  power loop ``tau_P``) whose reference is the ramp-limited MPPT power (N-mode, eq. 8) or the
  P-U droop of eqs. (17)-(18) (E-mode); the pitch PI on overspeed with back-calculation anti-windup; the IPBC
  N-mode ``u_dc2`` voltage PI (with the AEL-rating duty cap) and E-mode power-current PI with
  the selector of paper Fig. 7 and bumpless (back-calculation) transfer; the current-source-fed
  rectifier relations (``i_rect = P_dc/u_dc2``, ``U_ac = u_dc2 / dc_per_ac``); chain losses
  (load-dependent part off the DFIG power, no-load part ``c0`` as a DC-node conductance).

Piecewise-constant inputs set by the supervisor between samples: ``v_wind`` (m/s), ``mode_e``
(0 N / 1 E), ``ael_on``, ``dfig_on`` (0 while the generator is disconnected: after a trip, while
parked), ``ramp_on``, ``p_ael_ref`` (pu, the E-mode electrolyzer power reference), ``beta_ext``
(deg, a minimum pitch: a scheduler's request or the supervisor's feathering ramp; the overspeed
PI acts on top of it), ``brake_on`` (1 applies the parking brake) and ``p_dfig_max`` (pu, an
upper limit of the MSC reference: the supervisor ramps it up from 0 after a reconnection, so the
DFIG energizes the dead bus softly; 10 = no limit). The frequency is an output
equal to the MSC reference (slip-angle integration, paper Fig. 4): this fidelity carries no
frequency dynamics.

Wind envelope (``[envelope]``): the pitch PI's gains are scheduled over the measured pitch by
:func:`swse_opt.control.tuning.pitch_gain_factor` (0 - 90 deg); the generator delivers power only
while connected and above ``0.9 omega_A`` (a smoothstep to zero below: a DFIG cannot generate at
standstill); the parking brake is a torque ``T_brake tanh(omega / OMEGA_BRAKE_EPS)`` on the HSS,
added to the generator's torque ``T_e`` (the drive train's braking input). The electrolyzer is
fed through the IPBC's one-way inductor currents (:mod:`swse_opt.components.buck`): it cannot
feed the DC node.

Energy audit (``build_closed_loop(p, audit=True)``; off by default, it costs a fifth of the RK4
map): the running integrals ``e_aero`` (aerodynamic power), ``e_loss`` (friction, brake,
chain and no-load losses, IPBC conduction, less the diode clamp's ``p_block``) and ``e_ael``
(stack power), in pu s, close the balance ``e_aero = e_loss + e_ael + Delta(kinetic + DC-node +
inductor energy)`` to the integrator's accuracy (one-mass drive train).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..components.base import Component, Signals
from ..components.buck import ipbc_model
from ..components.drivetrain import drivetrain_model
from ..components.electrolyzer import ael_model, stack_current_for_power
from ..components.rectifier import dc_per_ac
from ..components.turbine import pitch_actuator_model, turbine_model
from ..params import SystemParams
from ..steady.droop import droop_power_pu
from ..steady.modes import ramp_limit_pu_s
from ..system import compose

__all__ = ["ClosedLoopModel", "build_closed_loop", "SUPERVISORY_INPUTS", "PlantInputs",
           "RUNNING_INTEGRALS", "OMEGA_BRAKE_EPS", "P_GATE_OFF", "P_CLIP_MARGIN", "piecewise_linear", "pitch_gain",
           "smoothstep"]

SUPERVISORY_INPUTS = ("v_wind", "mode_e", "ael_on", "dfig_on", "ramp_on", "p_ael_ref",
                      "beta_ext", "brake_on", "p_dfig_max")
RUNNING_INTEGRALS = ("h2", "e_dfig", "e_aero", "e_loss", "e_ael")
"""States that are running integrals (not part of a steady state; the last three only with
``audit``)."""
T_AW = 0.05      # s, anti-windup back-calculation time constant of every PI
TAU_RAMP = 0.01  # s, time constant of the ramp limiter's tracking (tanh-smoothed rate limit)
OMEGA_BRAKE_EPS = 0.005  # pu, speed over which the brake's torque reverses (tanh smoothing)
GAIN_KNOT_DEG = 5.0      # deg, knot spacing of the pitch gain schedule in the closed loop
P_GATE_OFF = 2e-3        # pu, electrolyzer power command below which an off IPBC blocks its gates
P_CLIP_MARGIN = 1e-6     # pu, the MSC clip sits this far above the tracking maximum: a point on
                         # the capped tracking curve is then not on the clip's kink (steady solve)


def smoothstep(x, lo, hi):
    """C1 step from 0 (x <= lo) to 1 (x >= hi)."""
    s = _clip((x - lo) / (hi - lo), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def _clip(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def piecewise_linear(x, grid, values):
    """``np.interp(x, grid, values)`` (held beyond the ends) as plain CasADi operations, a sum of
    hinges (cheaper inside the RK4 map than an interpolant call)."""
    grid, values = np.asarray(grid, float), np.asarray(values, float)
    slopes = np.diff(values) / np.diff(grid)
    out = values[0] + slopes[0] * _clip(x - grid[0], 0.0, grid[-1] - grid[0])
    for k in range(1, slopes.size):
        ds = slopes[k] - slopes[k - 1]
        if abs(ds) > 1e-12:
            out += ds * _clip(x - grid[k], 0.0, grid[-1] - grid[k])
    return out


def pitch_gain(p: SystemParams, beta):
    """The pitch PI's gain-correction factor at pitch ``beta`` (deg): the table of
    :func:`swse_opt.control.tuning.pitch_gain_factor` on knots ``GAIN_KNOT_DEG`` apart."""
    from ..control.tuning import pitch_gain_factor

    grid, factor = pitch_gain_factor(p)
    # a knot where the factor leaves 1, so the schedule stays flat at fine pitch (no kink of
    # the PI's Jacobian where the pitch rests)
    below = np.flatnonzero(factor < 1.0 - 1e-12)
    flat_end = grid[max(int(below[0]) - 1, 0)] if below.size else grid[-1]
    knots = np.unique(np.r_[np.arange(grid[0], grid[-1], GAIN_KNOT_DEG), grid[-1], flat_end])
    return piecewise_linear(beta, knots, np.interp(knots, grid, factor))


def control_model(p: SystemParams, audit: bool = False) -> Component:
    """Controllers and the rectifier/loss glue of the reduced closed loop (see module doc);
    ``audit`` adds the energy-audit integrals."""
    c, base = p.control, p.base
    sig = Signals()
    # states
    p_dfig = sig("p_dfig", "pu", "DFIG output power")
    p_rl = sig("p_rl", "pu", "ramp-limited MSC reference")
    x_p = sig("x_pitch", "deg", "pitch PI integrator")
    x_v = sig("x_v", "-", "IPBC voltage PI integrator (duty)")
    x_i = sig("x_i", "-", "IPBC current PI integrator (duty)")
    h2 = sig("h2", "kg", "hydrogen produced")
    p_cmd = sig("p_cmd", "pu", "electrolyzer power command (filtered E-mode reference)")
    sig("e_dfig", "pu*s", "DFIG energy")
    audit_x = ("e_aero", "e_loss", "e_ael") if audit else ()
    for n, label in zip(audit_x, ("aerodynamic energy", "energy lost on the way",
                                  "energy into the stack"), strict=False):
        sig(n, "pu*s", label)
    # inputs from other components
    w = sig("omega", "pu", "generator speed")
    p_mppt = sig("p_mppt", "pu", "MPPT power at the measured speed")
    P_m = sig("P_m", "W", "aerodynamic power")
    u_dc2 = sig("u_dc2", "V", "rectifier DC voltage")
    i_stack = sig("i_stack", "A", "electrolyzer current")
    u_stack = sig("u_stack", "V", "electrolyzer voltage")
    p_ael = sig("p_ael", "W", "electrolyzer power")
    mdot = sig("mdot_h2", "kg/s", "hydrogen rate")
    beta = sig("beta", "deg", "pitch angle")
    p_cond = sig("p_cond", "W", "IPBC conduction loss")
    p_block = sig("p_block", "W", "power added by the IPBC's one-way current clamp")
    v_w = sig("v_wind", "m/s", "hub wind (the nacelle anemometer)")
    # supervisory inputs
    mode_e = sig("mode_e", "-", "1 in E-mode")
    ael_on = sig("ael_on", "-", "1 when the electrolyzer is connected")
    dfig_on = sig("dfig_on", "-", "0 after a trip")
    ramp_on = sig("ramp_on", "-", "1 when the eq. (8) ramp limit is enforced")
    p_ref_ael = sig("p_ael_ref", "pu", "E-mode electrolyzer power reference")
    beta_ext = sig("beta_ext", "deg", "minimum pitch: scheduler request or feathering ramp")
    brake_on = sig("brake_on", "-", "1 when the parking brake is applied")
    p_max = sig("p_dfig_max", "pu", "upper limit of the MSC reference (soft start)")

    k_dc = dc_per_ac(p.rectifier.form)
    U_b = k_dc * p.grid.U_rated               # DC base of the node (V)
    u_ac = u_dc2 / U_b                        # pu, line RMS over U_rated
    n_ph = p.buck.groups * p.buck.phases_per_group
    R_eq = p.buck.R_L / n_ph
    e = p.electrolyzer
    I_rated = float(stack_current_for_power(e, e.P_rated))
    u_rated_stack = e.P_rated / I_rated
    u_dc_safe = ca.fmax(u_dc2, 1.0)

    # --- MSC: ramp-limited MPPT (N) or droop (E), first-order closed power loop
    delta = ramp_limit_pu_s(p)
    # N-mode: the MPPT power through the eq. (8) rate limiter; E-mode: the limiter state follows
    # the DFIG power freely, so a return to N-mode starts from the power actually delivered
    err = p_mppt - p_rl
    dp_n = ramp_on * delta * ca.tanh(err / (delta * TAU_RAMP)) + (1 - ramp_on) * err / TAU_RAMP
    dp_rl = (1 - mode_e) * dp_n + mode_e * (p_dfig - p_rl) / TAU_RAMP
    p_droop = droop_power_pu(u_ac, p, p_ref_ael * ael_on)
    p_ref = dfig_on * _clip((1 - mode_e) * p_rl + mode_e * p_droop, 0.0,
                            ca.fmin(p.turbine.P_track_max + P_CLIP_MARGIN, p_max))
    dp_dfig = (p_ref - p_dfig) / p.dfig.tau_P
    # the generator delivers only while connected (a trip opens its breaker at once) and above
    # 0.9 omega_A (no DFIG generates at standstill)
    t = p.turbine
    p_gen = dfig_on * smoothstep(w, 0.9 * t.omega_A, t.omega_A) * p_dfig
    T_gen = p_gen * p.P_base / (ca.fmax(w, 0.05) * base.omega_m)
    env = p.envelope
    T_brake = brake_on * env.T_brake * ca.tanh(w / OMEGA_BRAKE_EPS)
    T_e = T_gen + T_brake
    # load-dependent chain losses come off the DFIG power; the no-load part c0 is a conductance
    # at the rectifier DC node (c0 P_base at rated voltage), so an unloaded bus (electrolyzer
    # off, or after a trip) still has a discharge path
    lo = p.losses
    p_dc = ca.fmax(p_gen - (lo.c1 * p_gen + lo.c2 * p_gen ** 2), 0.0)
    p_noload = lo.c0 * u_ac ** 2
    i_rect = (p_dc - p_noload) * p.P_base / u_dc_safe

    # --- pitch PI on overspeed (speed limit omega_C), gains scheduled over the measured pitch,
    # back-calculation anti-windup
    gk = pitch_gain(p, beta)
    e_w = w - t.omega_C
    beta_u = gk * c.pitch_kp * e_w + x_p
    beta_pi = _clip(beta_u, t.pitch_min, t.pitch_max)
    beta_ref = ca.fmin(ca.fmax(beta_pi, beta_ext), t.pitch_max)
    # back-calculation keeps beta_u just below fine pitch while omega < omega_C, so the pitch
    # starts moving as the rotor approaches the limit: with the 10 deg/s rate limit this is what
    # keeps a fast-accelerating (light) rotor from overshooting omega_C
    dx_p = gk * c.pitch_ki * e_w + (beta_pi - beta_u) / T_AW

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
    # an electrolyzer switched off is brought to zero current by the current PI (i_ref follows
    # p_cmd down), then the IPBC's gates block (d = 0): the diode holds the current at zero
    gate = ca.fmax(ael_on, smoothstep(p_cmd, 0.0, P_GATE_OFF))
    d = _clip(gate * (sel_i * d_i + (1 - sel_i) * d_vc), p.buck.d_min, p.buck.d_max)
    dx_v = c.v_ki * e_v + (d - d_v) / T_AW
    dx_i = c.i_ki * e_i + (d - d_i) / T_AW

    # --- energy audit (pu): friction and brake on the HSS, chain and no-load losses, IPBC
    wb = base.omega_m
    p_fric = p.drivetrain.F_friction * (wb * w) ** 2 / p.P_base
    p_brake = T_brake * wb * w / p.P_base
    p_chain = p_gen - p_dc
    p_lost = p_fric + p_brake + p_chain + p_noload + (p_cond - p_block) / p.P_base
    ode = {"p_dfig": dp_dfig, "p_rl": dp_rl, "x_pitch": dx_p, "x_v": dx_v, "x_i": dx_i,
           "p_cmd": dp_cmd, "h2": mdot, "e_dfig": p_gen}
    if audit:
        ode.update(e_aero=P_m / p.P_base, e_loss=p_lost, e_ael=p_ael / p.P_base)
    y = {
        "T_e": T_e, "beta_ref": beta_ref, "d": d, "i_rect": i_rect,
        "u_ac_pu": dfig_on * u_ac, "f_hz": p.grid.f + 0 * w, "p_dfig_pu": p_gen,
        "p_ael_pu": p_ael / p.P_base, "p_mech_pu": P_m / p.P_base, "p_mppt_pu": p_mppt,
        "p_loss_pu": p_chain + p_noload, "p_ref_pu": p_ref,
        "h2_kg": h2, "u_dc2_V": u_dc2, "omega_pu": w, "T_brake": T_brake,
        "p_brake_pu": p_brake, "p_block_pu": p_block / p.P_base, "pitch_gain": gk,
        "v_wind_mps": v_w,
    }
    for name, unit, label in (
            ("T_e", "N*m", "electromagnetic torque"), ("beta_ref", "deg", "pitch reference"),
            ("d", "-", "IPBC duty"), ("i_rect", "A", "net current into the DC node"),
            ("u_ac_pu", "pu", "AC bus voltage (line RMS)"), ("f_hz", "Hz", "bus frequency"),
            ("p_dfig_pu", "pu", "DFIG power"), ("p_ael_pu", "pu", "electrolyzer power"),
            ("p_mech_pu", "pu", "aerodynamic power"), ("p_mppt_pu", "pu", "MPPT power"),
            ("p_loss_pu", "pu", "chain losses"), ("p_ref_pu", "pu", "MSC power reference"),
            ("h2_kg", "kg", "hydrogen produced"), ("u_dc2_V", "V", "rectifier DC voltage"),
            ("omega_pu", "pu", "generator speed"), ("T_brake", "N*m", "parking-brake torque"),
            ("p_brake_pu", "pu", "power dissipated in the brake"),
            ("p_block_pu", "pu", "power added by the IPBC's current clamp"),
            ("pitch_gain", "-", "pitch PI gain-correction factor"),
            ("v_wind_mps", "m/s", "hub wind")):
        sig.describe(name, unit, label)
    x = ("p_dfig", "p_rl", "x_pitch", "x_v", "x_i", "p_cmd", "h2", "e_dfig", *audit_x)
    u = ("omega", "p_mppt", "P_m", "u_dc2", "i_stack", "u_stack", "p_ael", "mdot_h2", "beta",
         "p_cond", "p_block", *SUPERVISORY_INPUTS)
    return Component.build("control", sig, x=x, u=u, ode=ode, y=y)


@dataclass
class PlantInputs:
    """Values of the piecewise-constant supervisory inputs (other than the wind)."""

    mode_e: float = 0.0
    ael_on: float = 1.0
    dfig_on: float = 1.0
    ramp_on: float = 0.0
    p_ael_ref: float = 0.0
    beta_ext: float = 0.0
    brake_on: float = 0.0
    p_dfig_max: float = 10.0


@dataclass(frozen=True)
class ClosedLoopModel:
    """The composed closed loop and its numeric functions.

    Attributes
    ----------
    component : Component
        The composed system (states ``x``, inputs = :data:`SUPERVISORY_INPUTS`).
    f : casadi.Function
        ``(t, x, u, z) -> (ode, alg, y)``.
    x_nominal : dict
        Scale of every state (for tolerances and scaled integration).
    params : SystemParams
        The parameter set it was built from.
    """

    component: Component
    f: ca.Function
    x_nominal: dict
    params: SystemParams = field(repr=False, default=None)

    @property
    def x(self):
        return self.component.x

    @property
    def y(self):
        return tuple(self.component.y)


def build_closed_loop(p: SystemParams, cp_source: str | None = None,
                      audit: bool = False) -> ClosedLoopModel:
    """Compose the reduced-fidelity closed loop for parameter set ``p``.

    ``cp_source`` ("analytic" or "table"; default: the set's ``[turbine.cp.table]`` when it has
    one, else the formula) is passed to :func:`swse_opt.components.turbine.turbine_model`;
    ``audit`` adds the energy-audit integrals of the module doc.
    """
    parts = [turbine_model(p, cp_source), drivetrain_model(p.drivetrain, p.base),
             pitch_actuator_model(p.turbine),
             ipbc_model(p.buck, per_group=True, common_duty=True), ael_model(p.electrolyzer),
             control_model(p, audit)]
    connect = {"turbine.omega": "omega_t"} if p.drivetrain.model == "two-mass" else {}
    comp = compose("swse_reduced", parts, connect)
    if tuple(comp.u) != SUPERVISORY_INPUTS and set(comp.u) != set(SUPERVISORY_INPUTS):
        raise RuntimeError(f"closed loop has unexpected external inputs {comp.u}")
    # order external inputs canonically
    comp = Component(name=comp.name, x=comp.x, u=SUPERVISORY_INPUTS, z=comp.z, sym=comp.sym,
                     ode=comp.ode, alg=comp.alg, y=comp.y, units=comp.units, labels=comp.labels)
    I_g = float(stack_current_for_power(p.electrolyzer, p.electrolyzer.P_rated))
    I_g /= p.buck.groups
    U_b = dc_per_ac(p.rectifier.form) * p.grid.U_rated
    nominal = {}
    for n in comp.x:
        nominal[n] = (U_b if n == "u_dc2" else I_g if n.startswith("i_L")
                      else 10.0 if n in ("beta", "x_pitch") else 1.0)
    return ClosedLoopModel(component=comp, f=comp.function("swse_reduced"), x_nominal=nominal,
                           params=p)
