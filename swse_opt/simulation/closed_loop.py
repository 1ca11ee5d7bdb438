"""The reduced-fidelity closed-loop SWSE system (electromechanical time scale) as one CasADi ODE.

Composed by signal name (:func:`swse_opt.system.compose`) from the foundation's components:

* ``turbine`` (Cp aerodynamics, eq. 1 tracking curve), ``drivetrain`` (one- or two-mass),
  ``pitch`` (servo with range and rate limits);
* ``ipbc`` (16-IPBC, per-group inductor currents, input capacitor = the rectifier DC node
  ``u_dc2``), ``ael`` (stack U-I, Faraday efficiency, H2 rate);
* ``control`` (this module): the MSC as a power-controlled current source (first-order closed
  power loop ``tau_P`` on the power at the DFIG terminals) whose reference is the ramp-limited
  MPPT power (N-mode, eq. 8) or the P-U droop of eqs. (17)-(18) (E-mode); the generator's
  braking torque ``T_e = (P_dfig + P_gen) / omega``, with the DFIG's and B2B converter's losses
  ``P_gen`` a static function of the operating point
  (:func:`swse_opt.components.component_losses.generator_losses_w`); the pitch PI on overspeed
  with back-calculation anti-windup; the IPBC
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
DFIG energizes the dead bus softly, and with mode switching holds it in N-mode at what the stack
absorbs at its rating, :func:`~swse_opt.steady.modes.n_mode_cap_pu`; 10 = no limit). The frequency is an output
equal to the MSC reference (slip-angle integration, paper Fig. 4): this fidelity carries no
frequency dynamics.

Wind envelope (``[envelope]``): the pitch PI's gains are scheduled over the measured pitch by
pole placement on the linearised rotor (:func:`swse_opt.components.pitch_schedule.pitch_schedule`,
0 - 90 deg); the generator delivers power only
while connected and above ``0.9 omega_A`` (a smoothstep to zero below: a DFIG cannot generate at
standstill); the parking brake is a torque ``T_brake tanh(omega / OMEGA_BRAKE_EPS)`` on the HSS,
added to the generator's torque ``T_e`` (the drive train's braking input). The electrolyzer is
fed through the IPBC's one-way inductor currents (:mod:`swse_opt.components.buck`): it cannot
feed the DC node.

Energy audit (``build_closed_loop(p, audit=True)``; off by default, it costs a fifth of the RK4
map): the running integrals ``e_aero`` (aerodynamic power), ``e_loss`` (friction, brake,
generator, chain and no-load losses, IPBC conduction, less the diode clamp's ``p_block``) and ``e_ael``
(stack power), in pu s, close the balance ``e_aero = e_loss + e_ael + Delta(kinetic + DC-node +
inductor energy)`` to the integrator's accuracy (one-mass drive train).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from ..components.base import Component, Signals
from ..components.buck import ipbc_model
from ..components.component_losses import generator_loss_pu
from ..components.drivetrain import drivetrain_model
from ..components.electrolyzer import ael_model, stack_current_for_power
from ..components.rectifier import dc_per_ac
from ..components.turbine import pitch_actuator_model, turbine_model
from ..params import SystemParams
from ..system import compose
from .local_control import (
    OMEGA_BRAKE_EPS,
    P_CLIP_MARGIN,
    P_GATE_OFF,
    central_laws,
    piecewise_linear,
    pitch_gains,
    smoothstep,
)

__all__ = ["ClosedLoopModel", "build_closed_loop", "SUPERVISORY_INPUTS", "PlantInputs",
           "RUNNING_INTEGRALS", "OMEGA_BRAKE_EPS", "P_GATE_OFF", "P_CLIP_MARGIN",
           "piecewise_linear", "pitch_gains", "smoothstep"]

SUPERVISORY_INPUTS = ("v_wind", "mode_e", "ael_on", "dfig_on", "ramp_on", "p_ael_ref",
                      "beta_ext", "brake_on", "p_dfig_max")
RUNNING_INTEGRALS = ("h2", "e_dfig", "e_aero", "e_loss", "e_ael")
"""States that are running integrals (not part of a steady state; the last three only with
``audit``)."""


def control_model(p: SystemParams, audit: bool = False) -> Component:
    """Controllers and the rectifier/loss glue of the reduced closed loop (see module doc);
    ``audit`` adds the energy-audit integrals.

    The control laws shared with the full-fidelity model are
    :func:`swse_opt.simulation.local_control.central_laws`; here they act on the MSC's
    first-order closed power loop ``p_dfig`` and on ``u_ac = u_dc2 / U_b``.
    """
    base = p.base
    sig = Signals()
    p_dfig = sig("p_dfig", "pu", "DFIG output power")
    laws = central_laws(p, sig, p_dfig, None)
    w, u_dc2, dfig_on = sig.sym["omega"], sig.sym["u_dc2"], sig.sym["dfig_on"]
    U_b = dc_per_ac(p.rectifier.form) * p.grid.U_rated     # DC base of the node (V)
    u_ac = u_dc2 / U_b                                     # pu of U_rated
    p_cond = sig("p_cond", "W", "IPBC conduction loss")
    p_block = sig("p_block", "W", "power added by the IPBC's one-way current clamp")
    audit_x = ("e_aero", "e_loss", "e_ael") if audit else ()
    for n, label in zip(audit_x, ("aerodynamic energy", "energy lost on the way",
                                  "energy into the stack"), strict=False):
        sig(n, "pu*s", label)
    # MSC: first-order closed power loop
    dp_dfig = (laws.p_ref - p_dfig) / p.dfig.tau_P
    # the generator delivers only while connected (a trip opens its breaker at once) and above
    # 0.9 omega_A (no DFIG generates at standstill)
    t = p.turbine
    gate = dfig_on * smoothstep(w, 0.9 * t.omega_A, t.omega_A)
    p_gen = gate * p_dfig
    # the shaft also feeds the DFIG's and B2B converter's own losses (static, at this point)
    p_gl = gate * generator_loss_pu(p, p_dfig, w, u_ac)
    T_gen = (p_gen + p_gl) * p.P_base / (ca.fmax(w, 0.05) * base.omega_m)
    T_brake = laws.y["T_brake"]
    # load-dependent chain losses come off the DFIG power; the no-load part c0 is a conductance
    # at the rectifier DC node (c0 P_base at rated voltage), so an unloaded bus (electrolyzer
    # off, or after a trip) still has a discharge path
    lo = p.losses
    p_dc = ca.fmax(p_gen - (lo.c1 * p_gen + lo.c2 * p_gen ** 2), 0.0)
    i_rect = (p_dc - laws.p_noload) * p.P_base / ca.fmax(u_dc2, 1.0)
    ode = {"p_dfig": dp_dfig, **laws.ode, "e_dfig": p_gen}
    # energy audit (pu): friction and brake on the HSS, chain and no-load losses, IPBC
    if audit:
        wb = base.omega_m
        p_lost = (p.drivetrain.F_friction * (wb * w) ** 2 / p.P_base + T_brake * wb * w / p.P_base
                  + p_gl + p_gen - p_dc + laws.p_noload + (p_cond - p_block) / p.P_base)
        ode.update(e_aero=sig.sym["P_m"] / p.P_base, e_loss=p_lost,
                   e_ael=sig.sym["p_ael"] / p.P_base)
    y = {**laws.y, "T_e": T_gen + T_brake, "i_rect": i_rect, "u_ac_pu": dfig_on * u_ac,
         "f_hz": p.grid.f + 0 * w, "p_dfig_pu": p_gen, "p_loss_pu": p_gen - p_dc + laws.p_noload,
         "p_gen_loss_pu": p_gl,
         "p_brake_pu": T_brake * base.omega_m * w / p.P_base, "p_block_pu": p_block / p.P_base}
    for name, unit, label in (
            ("T_e", "N*m", "generator and parking-brake torque (HSS)"),
            ("i_rect", "A", "net current into the DC node"),
            ("u_ac_pu", "pu", "AC bus voltage (line RMS)"), ("f_hz", "Hz", "bus frequency"),
            ("p_dfig_pu", "pu", "DFIG power"), ("p_loss_pu", "pu", "chain losses"),
            ("p_gen_loss_pu", "pu", "DFIG and B2B converter losses (static)"),
            ("p_brake_pu", "pu", "power dissipated in the brake"),
            ("p_block_pu", "pu", "power added by the IPBC's current clamp")):
        sig.describe(name, unit, label)
    return Component.build("control", sig, x=("p_dfig", *laws.states, *audit_x),
                           u=(*laws.inputs, "p_cond", "p_block"), ode=ode, y=y)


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
        """State names of the closed loop, in the order of its state vector."""
        return self.component.x

    @property
    def y(self):
        """Output names of the closed loop, in the order of its output vector."""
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
