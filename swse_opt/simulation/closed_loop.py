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
(0 N / 1 E), ``ael_on``, ``dfig_on`` (0 after a trip), ``ramp_on``, ``p_ael_ref`` (pu, the
E-mode electrolyzer power reference) and ``beta_ext`` (deg, a minimum pitch a scheduler may
request; the overspeed PI acts on top of it). The frequency is an output equal to the MSC reference
(slip-angle integration, paper Fig. 4): this fidelity carries no frequency dynamics.

An electrolyzer that is switched off is brought to zero current by the current controller
(``i_ref = 0``) and then held there: the averaged buck has no freewheeling-diode state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from ..components.base import Component, Signals
from ..components.buck import ipbc_model
from ..components.drivetrain import drivetrain_model
from ..components.electrolyzer import ael_model, stack_current_for_power
from ..components.losses import chain_loss_pu
from ..components.rectifier import dc_per_ac
from ..components.turbine import pitch_actuator_model, turbine_model
from ..params import SystemParams
from ..system import compose
from .local_control import central_laws

__all__ = ["ClosedLoopModel", "build_closed_loop", "SUPERVISORY_INPUTS", "PlantInputs"]

SUPERVISORY_INPUTS = ("v_wind", "mode_e", "ael_on", "dfig_on", "ramp_on", "p_ael_ref",
                      "beta_ext")


def control_model(p: SystemParams) -> Component:
    """Controllers and the rectifier/loss glue of the reduced closed loop (see module doc).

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
    # MSC: first-order closed power loop
    dp_dfig = (laws.p_ref - p_dfig) / p.dfig.tau_P
    T_e = p_dfig * p.P_base / (ca.fmax(w, 0.05) * base.omega_m)
    # load-dependent chain losses come off the DFIG power; the no-load part c0 is a conductance
    # at the rectifier DC node (c0 P_base at rated voltage), so an unloaded bus (electrolyzer
    # off, or after a trip) still has a discharge path
    lo = p.losses
    p_dc = dfig_on * ca.fmax(p_dfig - (lo.c1 * p_dfig + lo.c2 * p_dfig ** 2), 0.0)
    i_rect = (p_dc - laws.p_noload) * p.P_base / ca.fmax(u_dc2, 1.0)
    ode = {"p_dfig": dp_dfig, **laws.ode}
    y = {"T_e": T_e, **laws.y, "i_rect": i_rect, "u_ac_pu": dfig_on * u_ac,
         "f_hz": p.grid.f + 0 * w, "p_dfig_pu": p_dfig,
         "p_loss_pu": dfig_on * (chain_loss_pu(p_dfig, lo) - lo.c0) + laws.p_noload}
    for name, unit, label in (
            ("T_e", "N*m", "electromagnetic torque"), ("i_rect", "A", "net current into the DC node"),
            ("u_ac_pu", "pu", "AC bus voltage (line RMS)"), ("f_hz", "Hz", "bus frequency"),
            ("p_dfig_pu", "pu", "DFIG power"), ("p_loss_pu", "pu", "chain losses")):
        sig.describe(name, unit, label)
    return Component.build("control", sig, x=("p_dfig", *laws.states), u=laws.inputs, ode=ode,
                           y=y)


@dataclass
class PlantInputs:
    """Values of the piecewise-constant supervisory inputs (other than the wind)."""

    mode_e: float = 0.0
    ael_on: float = 1.0
    dfig_on: float = 1.0
    ramp_on: float = 0.0
    p_ael_ref: float = 0.0
    beta_ext: float = 0.0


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


def build_closed_loop(p: SystemParams, cp_source: str | None = None) -> ClosedLoopModel:
    """Compose the reduced-fidelity closed loop for parameter set ``p``.

    ``cp_source`` ("analytic" or "table"; default: the set's ``[turbine.cp.table]`` when it has
    one, else the formula) is passed to :func:`swse_opt.components.turbine.turbine_model`.
    """
    parts = [turbine_model(p, cp_source), drivetrain_model(p.drivetrain, p.base),
             pitch_actuator_model(p.turbine),
             ipbc_model(p.buck, per_group=True, common_duty=True), ael_model(p.electrolyzer),
             control_model(p)]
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
