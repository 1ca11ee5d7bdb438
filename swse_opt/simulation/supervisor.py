"""The central controller of paper Fig. 8 and the protection, as a discrete-time CasADi function.

Evaluated once per supervisory sample on the measured outputs, it updates its own state and the
piecewise-constant inputs of the plant. Being symbolic, it runs inside the same compiled
``mapaccum`` call as the plant integration, so a whole run costs a few CasADi calls; events are
decoded afterwards from the recorded supervisor states (:func:`decode_events`).

Mode logic (eqs. 8-10): N -> E as soon as any E-mode condition holds (electrolyzer full, MPPT
power below its minimum, ramp violated); E -> N only when none holds with the hysteresis margin
``[supervisor] hysteresis`` and the rotor is not shedding power at its speed limit (the
``omega_max`` flag set, with its hysteresis, and the pitch above fine by more than
``FINE_PITCH_TOL_DEG``: the wind then offers more than the MPPT power at the measured speed
says); both only after the minimum dwell time since the last change. With
``switching = 0`` (paper case 3) the mode never changes.

N-mode cap (state ``p_msc_max``, the plant input ``p_dfig_max``): with mode switching, N-mode's
MSC reference is held at most at the DFIG power the stack absorbs at its rating,
:func:`~swse_opt.steady.modes.n_mode_cap_pu`, the same boundary at which ``above_rated`` switches
N -> E (E -> N needs the MPPT power below it less the hysteresis). It binds only while that
switch is due (the minimum dwell after an E -> N change, the sample of a crossing), and only on
a set whose stack absorbs less than the turbine's tracking maximum (electrolyzer/turbine ratio
below 1; otherwise ``p_msc_max = p_lim`` and nothing changes). Without it, an E -> N change at
the stack's rating let the tracking MPPT power outgrow what the IPBC, at its duty cap, passes
to the stack, and the DC node charged to the overvoltage trip within the dwell. With
``switching = 0`` (paper case 3) there is no cap: the case shows what N-mode alone does.

E-mode electrolyzer reference: ``min(P_rated, P_avail)``, ramp-limited by eq. (14) when the ramp
limit is on; 0 (disconnected) when the MPPT power is below the minimum load.

On/off limits (flag ``onoff``, :data:`FLAGS`; scenario key ``onoff``, default ``"limits"``): the
stack's ``[electrolyzer.onoff]`` times (:func:`onoff_times`). A stop for too little wind first
descends to the shut-down allowance at the stack's ramp limit and comes no earlier than
``min_on_s`` after the start, unless the rotor stalls at ``omega_A`` (a stop in danger); no start,
and no E -> N (N-mode would connect the stack at once), before ``max(min_off_s, restart_hot_s)``
after the stop; a start jumps to the allowance at most and ramps. Each stop records its reason
(state ``off_code``: legal, stall, shutdown, trip, external setpoint; event ``ael_off``). Pitch to
idle (:mod:`.idle`, state ``idle``, event ``idle``): from a stop the pitch floor moves at the servo
rate to the idle angle of the measured wind, and after the restart to the hold angle of the
stack's power at ``omega_C``, down to fine pitch. ``onoff = 0`` is the paper's instantaneous
on/off. With ``onoff =`` :data:`ONOFF_RESERVE_TRIGGER` (scenario key ``stop_trigger =
"reserve"``) the energy-reserve trigger of :mod:`.stop_trigger` also steps the reference down
while a ramp-limited descent to the allowance would cost more than the kinetic energy above
``omega_B`` (states ``w_prev``, ``p_aero``: the torque-balance estimate of the aerodynamic
power; ``dsc``: the trigger acts in this sample; N -> E reason ``reserve``).

Protection (latched): AC overvoltage above ``U_trip`` for ``t_trip`` and rotor overspeed above
``omega_trip`` trip both the DFIG and the electrolyzer (blackout); the pitch is commanded to
feather at once (the servo's rate limit applies) and the parking brake engages below
``envelope.omega_brake`` or ``envelope.brake_delay`` after the trip: the unloaded rotor cannot
run away. The trip clears (event ``restart``, "trip cleared") ``protection.t_reset`` after it once the rotor is
parked; the turbine is then stopped as after a cut-out and restarts through the restart
sequence below when the filtered wind is back inside the envelope. The shipped sets derive
``omega_trip`` from the rotor (:func:`swse_opt.components.pitch_schedule.overspeed_trip_pu`).

Wind envelope (``[envelope]``), on the hub wind filtered with ``t_wind_filter`` (state ``v_f``):

* **shutdown** (``stop = 1``) when ``v_f`` rises above ``v_cut_out`` (event ``cut_out``) or falls
  below ``v_cut_in``: E-mode; the electrolyzer reference ramps down at the eq. (8) ramp limit and
  the electrolyzer switches off at its minimum load; then the pitch floor ``beta_floor`` ramps to
  ``pitch_max`` at ``feather_rate``; the DFIG disconnects once the rotor is below ``0.9 omega_A``;
  the brake engages below ``omega_brake``, or ``brake_delay`` after feathering if the feathered
  rotor has not slowed down (parked);
* **restart** (``stop = 2``) after ``restart_delay`` once ``v_f`` is back inside
  ``[v_cut_in + v_cut_in_hyst, v_cut_out - v_cut_out_hyst]`` (event ``cut_in`` after a low-wind
  stop): brake released, the pitch floor ramps down at ``feather_rate`` but not below the pitch
  of the largest Cp at the measured tip-speed ratio (45 deg at standstill); the DFIG connects
  above ``omega_connect`` in E-mode with the electrolyzer off (``stop = 0``), its power reference
  limited by ``p_lim``, which ramps from 0 to 1 pu over ``t_soft_start`` (the DC node is dead:
  an unlimited droop would charge its small capacitor in milliseconds and overshoot), and the
  E-mode logic starts the electrolyzer when the wind carries its minimum load.

Plant inputs this adds to the paper's (:data:`~swse_opt.simulation.closed_loop.SUPERVISORY_INPUTS`
by name): ``brake_on`` and ``p_dfig_max`` (= ``p_msc_max``: ``p_lim``, capped in N-mode); the feathering ramp enters through ``beta_ext`` (the larger of a
scheduler's pitch request and ``beta_floor``). Measurements (:data:`MEASURED`, plant outputs by
name) add ``v_wind_mps``, the nacelle anemometer.
"""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np

from ..components.chain_losses import ael_power_from_dfig_pu
from ..components.turbine import best_pitch, cp_optimum
from ..params import SystemParams
from ..steady.modes import CONDITIONS, ael_limits_pu, mode_flags, n_mode_cap_pu, ramp_limit_pu_s
from .closed_loop import SUPERVISORY_INPUTS, piecewise_linear
from .idle import hold_pitch_table
from .result import Event
from .stop_trigger import (
    AERO_FILTER_S,
    AERO_MARGIN,
    FINE_PITCH_TOL_DEG,
    RELEASE_FRACTION,
    aero_power_raw_pu,
    descent_deficit_pu_s,
    fine_pitch_aero_pu,
    kinetic_reserve_pu_s,
)

__all__ = ["SUP_STATES", "MEASURED", "EXTERNAL", "FLAGS", "ONOFF_RESERVE_TRIGGER",
           "supervisor_function",
           "plant_inputs", "initial_supervisor_state", "decode_events", "onoff_times",
           "FLAG_DEFAULTS", "STOP_NORMAL", "STOP_EMERGENCY"]

SUP_STATES = ("mode_e", "ael_on", "dfig_on", "p_ael_ref", "beta_ext", "t_last", "t_ael",
              "ov_t", "p_prev", "f_omega", "f_wmin", "f_ael", "f_umax", "trip_code",
              "cond_code", "v_f", "stop", "stop_code", "t_stop", "beta_floor", "brake_on",
              "t_feather", "p_lim", "t_ready", "off_code", "idle", "w_prev", "p_aero", "dsc",
              "p_msc_max")
EXTERNAL = ("use_ext", "p_ael_ext", "ael_on_ext", "beta_ext")
"""External references (a scheduler in the loop): with ``use_ext = 1`` the electrolyzer
follows ``p_ael_ext`` in power-current control, the DFIG holds the bus on the droop (the E-mode
structure), no mode logic runs; protection stays active."""
FLAGS = ("ramp_on", "switching", "onoff", "stop_cmd")
"""Run flags: eq. (8) ramp limit, mode switching (0: paper case 3), and ``onoff``: 1 the
electrolyzer's on/off limits, ramped stops and the pitch-to-idle policy with the paper's stop
trigger; :data:`ONOFF_RESERVE_TRIGGER` (2) the same with the energy-reserve stop trigger
(:mod:`.stop_trigger`, scenario key ``stop_trigger = "reserve"``); 0 the paper's instantaneous
on/off (scenario key ``onoff = "paper-instant"``). ``stop_cmd``: an operator's stop command,
:data:`STOP_NORMAL` (the normal shutdown sequence of a cut-out, held parked while the command
stands, restart once it is withdrawn) or :data:`STOP_EMERGENCY` (emergency stop: generator and
electrolyzer off at once, feather at the servo's rate, brake; cleared like a trip, after
``protection.t_reset`` once the command is withdrawn). A caller that passes fewer flags gets
``onoff = 1`` and ``stop_cmd = 0`` (:data:`FLAG_DEFAULTS`)."""
FLAG_DEFAULTS = (0.0, 0.0, 1.0, 0.0)
STOP_NORMAL, STOP_EMERGENCY = 1.0, 2.0
ONOFF_RESERVE_TRIGGER = 2.0
MEASURED = ("omega_pu", "p_dfig_pu", "p_mppt_pu", "p_ael_pu", "u_ac_pu", "v_wind_mps",
            "beta_out")
_TRIPS = {1: "overvoltage", 2: "overspeed"}
_STOPS = {1: "cut-out", 2: "below cut-in", 3: "trip", 4: "stop command"}
_ESTOP = 3   # trip_code of an emergency stop (not a protection trip)
# off_code: why the electrolyzer last went off (decoded into the ael_off event)
OFF_LEGAL, OFF_STALL, OFF_SHUTDOWN, OFF_TRIP, OFF_EXTERNAL = 1.0, 2.0, 3.0, 4.0, 5.0
_SHUTDOWN_BIT = 8   # cond_code bit of an N->E change forced by a shutdown
_RESERVE_BIT = 16   # cond_code bit of an N->E change forced by the energy-reserve trigger
IDLE_HELD, IDLE_RESTART = 1.0, 2.0   # idle state: held off at the idle angle / restarting
P_LIM_OFF = 10.0    # pu, value of the soft-start limit p_lim when it does not act
_LIMITS = (("f_omega", "omega_max"), ("f_wmin", "omega_min"), ("f_ael", "p_ael_rated"),
           ("f_umax", "u_ac_max"))


def _limit_bounds(p: SystemParams):
    """(set, clear) tests of the three limit flags as functions of a measurement dict."""
    w_c, w_b, u_max = p.turbine.omega_C, p.turbine.omega_B, p.grid.U_max / p.grid.U_rated
    rated = ael_limits_pu(p)[1]
    return {
        "f_omega": (lambda m: m["omega_pu"] >= w_c * (1 - 2e-3),
                    lambda m: m["omega_pu"] < 0.98 * w_c),
        "f_ael": (lambda m: m["p_ael_pu"] >= rated * (1 - 1e-3),
                  lambda m: m["p_ael_pu"] < 0.98 * rated),
        "f_umax": (lambda m: m["u_ac_pu"] > u_max, lambda m: m["u_ac_pu"] < u_max - 0.01),
        "f_wmin": (lambda m: m["omega_pu"] <= w_b * (1 + 2e-3),
                   lambda m: m["omega_pu"] > 1.02 * w_b),
    }


def _start_pitch(p: SystemParams, w, v):
    """Pitch floor of a starting rotor (deg): the pitch of the largest Cp at the measured
    tip-speed ratio (:func:`~swse_opt.components.turbine.best_pitch`, 45 deg at standstill down
    to fine pitch near the optimum), so the rotor accelerates from standstill."""
    lam_opt, _ = cp_optimum(p.turbine.cp)
    grid = np.linspace(0.0, lam_opt, 33)
    beta = best_pitch(p.turbine.cp, grid, p.turbine.pitch_max)
    lam = w * p.base.omega_m / p.turbine.gear_ratio * p.turbine.R / ca.fmax(v, 0.1)
    return piecewise_linear(lam, grid, beta)


_MPPT_TABLES: dict = {}


def _steady_mppt_table(p: SystemParams) -> tuple[np.ndarray, np.ndarray]:
    """``(v grid, pu)`` of :func:`_steady_mppt`, cached on the values of every section but
    ``[control]`` (the equilibria do not read it; a droop sweep rebuilds the supervisor once
    per ``x``: ~100 equilibria each time) and the optional ones."""
    from ..steady.operating_point import turbine_equilibrium

    key = (tuple(getattr(p, f.name) for f in dataclasses.fields(p)
                 if f.name not in ("control", "optional", "name", "source", "description")),
           json.dumps(p.optional, sort_keys=True, default=str))
    hit = _MPPT_TABLES.get(key)
    if hit is None:
        grid = np.arange(0.0, p.envelope.v_cut_out + 1e-9, 0.25)
        vals = []
        for vi in grid:
            eq = turbine_equilibrium(p, float(vi)) if vi > 0 else None
            vals.append(0.0 if eq is None else min(eq[2], p.turbine.P_track_max))
        if len(_MPPT_TABLES) > 32:
            _MPPT_TABLES.clear()
        hit = _MPPT_TABLES[key] = (grid, np.array(vals))
    return hit


def _steady_mppt(p: SystemParams, v):
    """Steady MPPT DFIG power (pu) at wind ``v`` (m/s): the tracking-curve equilibrium of
    :func:`~swse_opt.steady.operating_point.turbine_equilibrium` on a 0.25 m/s grid."""
    grid, vals = _steady_mppt_table(p)
    return piecewise_linear(v, grid, vals)


def _brake(s, w, t, feathered, t_feather, env):
    """The parking brake engages, once feathered, below ``omega_brake`` or ``brake_delay``
    after feathering whatever the speed (a rotor the feathered blades do not slow); it stays
    applied while stopped."""
    late = t - t_feather >= env.brake_delay - 1e-9
    return ca.logic_or(s["brake_on"] > 0.5,
                       ca.logic_and(feathered, ca.logic_or(w < env.omega_brake, late)))


def onoff_times(p: SystemParams) -> tuple[float, float]:
    """``(min_on_s, off_s)`` of ``[electrolyzer.onoff]``: the minimum on time before a
    voluntary stop and the time from a stop to the next start, ``max(min_off_s,
    restart_hot_s)`` (the stack waits in hot standby)."""
    o = p.electrolyzer.onoff
    return float(o.min_on_s), float(max(o.min_off_s, o.restart_hot_s))


def _hold_pitch(p: SystemParams, v, p_ael, omega_pu=None):
    """Hold angle (deg) at wind ``v`` (m/s) and electrolyzer power ``p_ael`` (pu) for the speed
    ``omega_pu``: the tables of :func:`~swse_opt.simulation.idle.hold_pitch_table`, linear in
    both."""
    v_grid, loads, beta = hold_pitch_table(p, omega_pu=omega_pu)
    out = 0.0
    for i in range(loads.size):
        hat = piecewise_linear(p_ael, loads, np.eye(loads.size)[i])
        out = out + hat * piecewise_linear(v, v_grid, beta[i])
    return out


def _idle_step(p: SystemParams, s, v, p_ael, off, limits_on, n_mode, t_on, floor_down):
    """``(idle, floor)`` of the pitch-to-idle policy for the next sample.

    From a stop (``off`` and the stack on before, or idle already: a run that starts with the
    stack off keeps its operating point) the floor moves, at the servo's rate limit, to the idle
    angle at the measured wind ``v`` (``idle = IDLE_HELD``) while the stack is off; after the
    restart it follows the hold angle at ``omega_C`` of the stack's power ``p_ael`` (pu) down
    to fine pitch (``IDLE_RESTART``), for at most the time the stack needs to ramp from its
    shut-down allowance to its rating (``t_on`` s since the start), or until N-mode's tracking
    takes over; otherwise ``floor_down``.
    """
    p_min, p_rated = ael_limits_pu(p)
    allowance = max(p_min, p.electrolyzer.startup_frac * p_rated)
    t_soft = (p_rated - allowance) / ramp_limit_pu_s(p)
    r = p.turbine.pitch_rate_max * p.supervisor.sample
    target = ca.if_else(off, _hold_pitch(p, v, 0.0),
                        _hold_pitch(p, v, p_ael, p.turbine.omega_C))
    toward = s["beta_floor"] + ca.fmin(ca.fmax(target - s["beta_floor"], -r), r)
    restarting = ca.logic_and(ca.logic_and(s["idle"] > 0.5, ca.logic_not(n_mode)),
                              ca.logic_and(toward > p.turbine.pitch_min + 1e-6, t_on < t_soft))
    held = ca.logic_and(off, ca.logic_or(s["idle"] > 0.5, s["ael_on"] > 0.5))
    idle = ca.if_else(limits_on, ca.if_else(held, IDLE_HELD,
                                            ca.if_else(restarting, IDLE_RESTART, 0.0)), 0.0)
    return idle, ca.if_else(idle > 0.5, toward, floor_down)


def supervisor_function(p: SystemParams) -> ca.Function:
    """``sup(s, meas, t, flags, ext) -> s_next`` for one supervisory sample.

    Parameters of the returned function: ``s`` supervisor state (:data:`SUP_STATES`), ``meas``
    measured outputs at time ``t`` (:data:`MEASURED`), ``t`` (s), ``flags`` (:data:`FLAGS`),
    ``ext`` external references (:data:`EXTERNAL`).
    """
    s_sym = ca.SX.sym("s", len(SUP_STATES))
    m_sym = ca.SX.sym("m", len(MEASURED))
    t = ca.SX.sym("t")
    fl = ca.SX.sym("flags", len(FLAGS))
    ext_sym = ca.SX.sym("ext", len(EXTERNAL))
    ext = dict(zip(EXTERNAL, ca.vertsplit(ext_sym), strict=True))
    use_ext = ext["use_ext"] > 0.5
    ramp_on, switching, onoff = fl[0], fl[1], fl[2]
    cmd_stop = ca.logic_and(fl[3] > 0.5, fl[3] < 1.5)
    cmd_estop = fl[3] > 1.5
    s = dict(zip(SUP_STATES, ca.vertsplit(s_sym), strict=True))
    m = dict(zip(MEASURED, ca.vertsplit(m_sym), strict=True))
    sup, pr, env, tb = p.supervisor, p.protection, p.envelope, p.turbine
    dt = sup.sample
    p_min, p_rated = ael_limits_pu(p)
    step = ramp_limit_pu_s(p) * dt
    min_on_s, off_s = onoff_times(p)
    allowance = max(p_min, p.electrolyzer.startup_frac * p_rated)   # shut-down allowance (pu)
    limits_on = onoff > 0.5
    reserve_on = onoff > ONOFF_RESERVE_TRIGGER - 0.5
    w = m["omega_pu"]
    # aerodynamic power from the torque balance, filtered (module :mod:`.stop_trigger`)
    a_a = 1.0 - float(np.exp(-dt / AERO_FILTER_S))
    p_aero = s["p_aero"] + a_a * (aero_power_raw_pu(p, m["p_dfig_pu"], w, s["w_prev"], dt)
                                  - s["p_aero"])

    # wind filter (exact discretisation of a first-order lag)
    a_f = 1.0 - float(np.exp(-dt / env.t_wind_filter))
    v_f = s["v_f"] + a_f * (m["v_wind_mps"] - s["v_f"])

    # protection: armed until it has tripped once (latched)
    was_tripped = s["trip_code"] > 0.5
    over = m["u_ac_pu"] > pr.U_trip
    ov_t = ca.if_else(over, ca.if_else(s["ov_t"] < 0, 0.0, s["ov_t"] + dt), -1.0)
    trip_ov = ov_t >= pr.t_trip - 1e-9
    trip_os = w > pr.omega_trip
    trip = ca.logic_and(ca.logic_not(was_tripped),
                        ca.logic_or(ca.logic_or(trip_ov, trip_os), cmd_estop))

    # limit flags with hysteresis
    flags = {}
    for key, (on, off) in _limit_bounds(p).items():
        flags[key] = ca.if_else(on(m), 1.0, ca.if_else(off(m), 0.0, s[key]))

    # --- running: mode logic, Fig. 8. With the electrolyzer off, the MPPT power at the
    # measured speed overstates what the wind gives (an unloaded rotor speeds up on the right
    # flank of Cp): the start decisions take the smaller of it and the steady MPPT power at the
    # anemometer's wind, so a light wind does not chatter the electrolyzer on and off
    p_mppt = ca.if_else(s["ael_on"] > 0.5, m["p_mppt_pu"],
                        ca.fmin(m["p_mppt_pu"], _steady_mppt(p, m["v_wind_mps"])))
    dp = (m["p_dfig_pu"] - s["p_prev"]) / dt
    c = mode_flags(p_mppt, p, dp, ramp_on)
    cm = mode_flags(p_mppt, p, dp, ramp_on, sup.hysteresis)
    any_c = ca.logic_or(ca.logic_or(c[0], c[1]), c[2])
    any_cm = ca.logic_or(ca.logic_or(cm[0], cm[1]), cm[2])
    dwell_ok = t - s["t_last"] >= sup.dwell - 1e-9
    is_e = s["mode_e"] > 0.5
    switching = switching * ca.logic_not(use_ext)
    # energy-reserve trigger (module :mod:`.stop_trigger`): step the reference down while a
    # descent at the ramp limit from it, with the aerodynamic estimate less its margin, would
    # cost more than the kinetic energy above omega_B (a pitched rotor counts the fine-pitch
    # power at the anemometer's wind); no N-mode while the curve's own load could not be paid
    was_on = s["ael_on"] > 0.5
    armed = ca.logic_and(ca.logic_and(reserve_on, was_on), ca.logic_not(use_ext))
    pitched = m["beta_out"] > tb.pitch_min + FINE_PITCH_TOL_DEG
    a_est = ca.if_else(pitched, ca.fmax(p_aero, fine_pitch_aero_pu(p, w, m["v_wind_mps"])), p_aero)
    a_m = (1.0 - AERO_MARGIN) * a_est
    reserve = kinetic_reserve_pu_s(p, w)
    t_hold = s["t_ael"] + min_on_s - t
    ref_now = ca.if_else(is_e, s["p_ael_ref"], m["p_ael_pu"])
    fire = ca.logic_and(armed, descent_deficit_pu_s(p, ref_now, a_m, t_hold) >= reserve)
    curve_ref = ael_power_from_dfig_pu(m["p_mppt_pu"], p.losses)
    hold_e = ca.logic_and(armed, descent_deficit_pu_s(p, curve_ref, a_m, t_hold)
                          >= RELEASE_FRACTION * reserve)
    any_c = ca.logic_or(any_c, fire)
    # no E -> N while the rotor is at its speed limit (the omega_max flag, with its hysteresis)
    # with the blades shedding power: the wind then offers more than the MPPT power at the
    # measured speed says. On a region-2 1/2 torque line the tracking power falls from the
    # stack's rating to 0.58 pu within 0.4 % of speed below omega_C, and every dip of the
    # pitch-regulated rotor read as "eqs. 8-9 hold" (about 230 mode changes in 10 minutes)
    shedding = ca.logic_and(pitched, flags["f_omega"] > 0.5)
    any_cm = ca.logic_or(ca.logic_or(ca.logic_or(any_cm, fire), hold_e), shedding)
    to_e = switching * ca.logic_and(ca.logic_and(ca.logic_not(is_e), any_c), dwell_ok)
    soft_done = s["p_lim"] >= tb.P_track_max   # no E -> N during a soft start
    # nor, with the on/off limits, while the stack is off or restarting (idle): N-mode would
    # connect it at once at the MPPT power; a start is E-mode's (after the restart time, from
    # the allowance, ramped while the pitch comes down with the load)
    held = ca.logic_and(onoff > 0.5, ca.logic_or(s["ael_on"] < 0.5, s["idle"] > 0.5))
    soft_done = ca.logic_and(soft_done, ca.logic_not(held))
    to_n = switching * ca.logic_and(ca.logic_and(ca.logic_and(is_e, dwell_ok), soft_done),
                                    ca.logic_not(any_cm))
    mode_e = ca.if_else(to_e, 1.0, ca.if_else(to_n, 0.0, s["mode_e"]))
    changed = ca.logic_or(to_e, to_n)

    # electrolyzer reference and connection
    ref0 = ca.if_else(to_e, m["p_ael_pu"], s["p_ael_ref"])
    p_avail = ael_power_from_dfig_pu(p_mppt, p.losses)
    in_e = mode_e > 0.5
    # connection with hysteresis and a minimum off time, so a rotor recovering from a lull
    # does not chatter the electrolyzer on and off. With the on/off limits: no start before
    # t_ready (minimum off / hot-restart time after the last stop); a stop for too little wind
    # first descends to the shut-down allowance at the stack's ramp limit and waits out the
    # minimum on time at P_min, unless the rotor stalls (omega_A: danger, a stop at once)
    may_start = ca.logic_and(p_avail >= p_min + sup.hysteresis,
                             t - s["t_ael"] >= sup.dwell - 1e-9)
    may_start = ca.logic_and(may_start, ca.logic_or(ca.logic_not(limits_on),
                                                    t >= s["t_ready"] - 1e-9))
    wind_ok = p_avail >= p_min
    stall = w <= tb.omega_A
    descend = ca.logic_and(ca.logic_and(limits_on, ca.logic_or(ca.logic_not(wind_ok), fire)),
                           ca.logic_not(stall))
    not_yet = ca.logic_or(t - s["t_ael"] < min_on_s - 1e-9, ref0 > allowance + 1e-9)
    keep_on = ca.logic_or(wind_ok, ca.logic_and(descend, not_yet))
    want_on = ca.if_else(in_e, ca.if_else(was_on, keep_on, may_start), 1.0)
    target = ca.if_else(want_on, ca.if_else(descend, ca.fmax(ref0 - step, p_min),
                                            ca.fmin(p_rated, p_avail)), 0.0)
    # with the limits a start jumps to the allowance at most, and the restart (idle) phase
    # ramps at the stack's limit
    start = ca.logic_and(limits_on, ca.logic_not(was_on))
    ref0 = ca.if_else(start, allowance - step, ref0)
    limited = ca.fmin(ca.fmax(target, ref0 - step), ref0 + step)
    ramped = ca.logic_or(ramp_on > 0.5, ca.logic_and(limits_on, ca.logic_or(start, s["idle"] > 0.5)))
    target = ca.if_else(ramped, limited, target)
    # why it goes off: from the allowance after the minimum on time (legal), or a stall
    off_run = ca.if_else(ca.logic_and(limits_on, ca.logic_and(stall, not_yet)), OFF_STALL,
                         OFF_LEGAL)
    p_ref = ca.if_else(in_e, target, m["p_ael_pu"])
    ext_on = ext["ael_on_ext"] > 0.5
    mode_e = ca.if_else(use_ext, 1.0, mode_e)
    p_ref = ca.if_else(use_ext, ext["p_ael_ext"] * ext_on, p_ref)
    want_on = ca.if_else(use_ext, ext_on, want_on)
    beta_sched = ca.if_else(use_ext, ext["beta_ext"], 0.0)
    off_run = ca.if_else(use_ext, OFF_EXTERNAL, off_run)
    floor_down = ca.fmax(s["beta_floor"] - env.feather_rate * dt, 0.0)
    # pitch to idle while the electrolyzer is off (no load but the no-load losses), then down
    # with the stack's power as it restarts (module :mod:`.idle`)
    idle, floor_run = _idle_step(p, s, m["v_wind_mps"], ca.fmax(m["p_ael_pu"], p_ref),
                                 want_on < 0.5, limits_on,
                                 ca.logic_and(mode_e < 0.5, ca.logic_not(use_ext)),
                                 ca.if_else(start, 0.0, t - s["t_ael"]), floor_down)
    code = c[0] * 1 + c[1] * 2 + c[2] * 4 + fire * _RESERVE_BIT
    run = {
        "mode_e": mode_e, "ael_on": want_on, "dfig_on": 1.0, "p_ael_ref": p_ref,
        "beta_ext": ca.fmax(beta_sched, floor_run),
        "t_last": ca.if_else(changed, t, s["t_last"]), "ov_t": ov_t, "p_prev": m["p_dfig_pu"],
        "t_ael": ca.if_else((want_on > 0.5) != was_on, t, s["t_ael"]),
        **flags, "trip_code": 0.0, "cond_code": ca.if_else(to_e, code, 0.0), "v_f": v_f,
        "stop": 0.0, "stop_code": 0.0, "t_stop": s["t_stop"], "beta_floor": floor_run,
        "brake_on": 0.0, "t_feather": s["t_feather"],
        "p_lim": ca.fmin(s["p_lim"] + dt / env.t_soft_start, P_LIM_OFF),
        "t_ready": s["t_ready"], "off_code": off_run, "idle": idle,
        "w_prev": w, "p_aero": p_aero, "dsc": ca.if_else(fire, 1.0, 0.0),
        "p_msc_max": s["p_msc_max"],   # set below from the next state of every branch
    }

    # --- envelope: leave the running state below cut-in or above cut-out
    cut_out = v_f > env.v_cut_out
    low = v_f < env.v_cut_in
    leave = ca.logic_or(ca.logic_or(cut_out, low), cmd_stop)
    # --- stopping / parked (stop = 1): ramp the electrolyzer down, then feather, then brake
    ref_dn = ca.fmax(s["p_ael_ref"] - step, 0.0)
    ael_stays = ca.logic_and(s["ael_on"] > 0.5, ref_dn > p_min)
    ael_dn = ca.if_else(ael_stays, 1.0, 0.0)
    floor_up = ca.if_else(ael_stays, s["beta_floor"],
                          ca.fmin(s["beta_floor"] + env.feather_rate * dt, tb.pitch_max))
    connected = ca.logic_and(s["dfig_on"] > 0.5, w >= 0.9 * tb.omega_A)
    feathered = floor_up >= tb.pitch_max - 1e-9
    t_feather = ca.if_else(ca.logic_and(feathered, s["beta_floor"] < tb.pitch_max - 1e-9), t,
                           s["t_feather"])
    brake = _brake(s, w, t, feathered, t_feather, env)
    stopping = dict(run, mode_e=1.0, ael_on=ael_dn, p_ael_ref=ca.if_else(ael_stays, ref_dn, 0.0),
                    dfig_on=ca.if_else(connected, 1.0, 0.0), beta_floor=floor_up,
                    beta_ext=floor_up, brake_on=ca.if_else(brake, 1.0, 0.0), stop=1.0,
                    t_feather=t_feather,
                    stop_code=s["stop_code"], t_stop=s["t_stop"], t_last=s["t_last"],
                    cond_code=0.0, t_ael=ca.if_else(ael_stays, s["t_ael"], t),
                    off_code=OFF_SHUTDOWN, idle=0.0)
    # entering the stop from the running state (the first sample of the sequence)
    entering = dict(stopping, stop_code=ca.if_else(cmd_stop, 4.0, ca.if_else(cut_out, 1.0, 2.0)),
                    t_stop=t,
                    ael_on=s["ael_on"], p_ael_ref=ca.if_else(is_e, s["p_ael_ref"], m["p_ael_pu"]),
                    beta_floor=s["beta_floor"], beta_ext=s["beta_floor"], brake_on=0.0,
                    dfig_on=s["dfig_on"], t_last=ca.if_else(is_e, s["t_last"], t),
                    cond_code=ca.if_else(is_e, 0.0, float(_SHUTDOWN_BIT)))
    # --- restart (stop = 2) once the wind is back inside the band after the delay
    back = ca.logic_and(v_f >= env.v_cut_in + env.v_cut_in_hyst,
                        v_f <= env.v_cut_out - env.v_cut_out_hyst)
    may_restart = ca.logic_and(back, t - s["t_stop"] >= env.restart_delay - 1e-9)
    # never while tripped (stop_code 3: the reset sets 1) nor while a stop command stands
    may_restart = ca.logic_and(ca.logic_and(may_restart, ca.logic_not(cmd_stop)),
                               ca.logic_or(s["stop_code"] < 2.5, s["stop_code"] > 3.5))
    floor_start = ca.fmax(floor_down, _start_pitch(p, w, m["v_wind_mps"]))
    starting = dict(stopping, ael_on=0.0, p_ael_ref=0.0, stop=2.0, brake_on=0.0,
                    beta_floor=floor_start, beta_ext=floor_start,
                    dfig_on=ca.if_else(s["dfig_on"] > 0.5, 1.0, 0.0))
    # the generator connects above omega_connect: running again, E-mode, electrolyzer off
    connect = ca.logic_or(s["dfig_on"] > 0.5, w >= env.omega_connect)
    reconnect = dict(run, mode_e=1.0, ael_on=0.0, p_ael_ref=0.0, t_last=t, t_ael=t,
                     cond_code=0.0, t_stop=s["t_stop"], p_lim=0.0,
                     idle=ca.if_else(limits_on, IDLE_HELD, 0.0))   # idle until the stack starts
    # --- tripped (latched): disconnected, feather at once, brake below omega_brake
    t_trip = ca.if_else(was_tripped, s["t_stop"], t)
    tripped = dict(s, dfig_on=0.0, ael_on=0.0, p_ael_ref=0.0, ov_t=ov_t, v_f=v_f,
                   beta_floor=tb.pitch_max, beta_ext=tb.pitch_max, stop=1.0, stop_code=3.0,
                   t_stop=t_trip, t_feather=t_trip, off_code=OFF_TRIP, idle=0.0,
                   brake_on=ca.if_else(_brake(s, w, t, True, t_trip, env), 1.0, 0.0),
                   trip_code=ca.if_else(was_tripped, s["trip_code"],
                                        ca.if_else(trip_ov, 1.0, ca.if_else(trip_os, 2.0,
                                                                            float(_ESTOP)))))

    # --- reset: a latched trip clears t_reset after it once the rotor is parked (brake on);
    # the turbine is then stopped as after a cut-out and restarts through the normal sequence
    # when the wind is back inside the envelope (after restart_delay since the trip)
    reset = ca.logic_and(ca.logic_and(ca.logic_and(was_tripped, s["brake_on"] > 0.5),
                                      t - s["t_stop"] >= pr.t_reset - 1e-9),
                         ca.logic_not(cmd_estop))
    cleared = dict(tripped, trip_code=0.0, stop_code=1.0, ov_t=-1.0)

    phase = s["stop"]
    out = []
    for k in SUP_STATES:
        running = ca.if_else(leave, entering[k], run[k])
        stop1 = ca.if_else(may_restart, starting[k], stopping[k])
        stop2 = ca.if_else(connect, reconnect[k], starting[k])
        normal = ca.if_else(phase < 0.5, running, ca.if_else(phase < 1.5, stop1, stop2))
        latched = ca.if_else(reset, cleared[k], tripped[k])
        out.append(ca.if_else(ca.logic_or(trip, was_tripped), latched, normal))
    # a stop (any branch) starts the minimum off / hot-restart time and records its reason
    nxt = dict(zip(SUP_STATES, out, strict=True))
    went_off = ca.logic_and(s["ael_on"] > 0.5, nxt["ael_on"] < 0.5)
    nxt["t_ready"] = ca.if_else(went_off, t + ca.if_else(limits_on, off_s, 0.0), s["t_ready"])
    # the estimate runs in every phase; the trigger acts only while running
    nxt["w_prev"], nxt["p_aero"] = w, p_aero
    nxt["dsc"] = ca.if_else(ca.logic_or(ca.logic_or(trip, was_tripped),
                                        ca.logic_or(phase > 0.5, leave)), 0.0, run["dsc"])
    nxt["off_code"] = ca.if_else(went_off, nxt["off_code"], s["off_code"])
    # the MSC's upper limit for the next sample: the soft-start limit, and in N-mode with mode
    # switching the power the stack absorbs at its rating (the N -> E boundary, n_mode_cap_pu)
    cap_n = n_mode_cap_pu(p)
    nxt["p_msc_max"] = nxt["p_lim"] if cap_n is None else ca.if_else(
        ca.logic_and(switching > 0.5, nxt["mode_e"] < 0.5), ca.fmin(nxt["p_lim"], cap_n),
        nxt["p_lim"])
    out = [nxt[k] for k in SUP_STATES]
    return ca.Function("supervisor", [s_sym, m_sym, t, fl, ext_sym], [ca.vertcat(*out)],
                       ["s", "meas", "t", "flags", "ext"], ["s_next"])


def plant_inputs(v_wind, s, ramp_on) -> list:
    """Plant inputs (:data:`SUPERVISORY_INPUTS` order) from the wind (m/s), the supervisor
    state ``s`` (sequence in :data:`SUP_STATES` order; numbers or CasADi) and ``ramp_on``."""
    si = dict(zip(SUP_STATES, s, strict=True))
    vals = {"v_wind": v_wind, "ramp_on": ramp_on,
            **{k: si[k] for k in ("mode_e", "ael_on", "dfig_on", "p_ael_ref", "beta_ext",
                                  "brake_on")}, "p_dfig_max": si["p_msc_max"]}
    return [vals[k] for k in SUPERVISORY_INPUTS]


def initial_supervisor_state(p: SystemParams, mode: str, ael_on: bool, p_ael_ref: float,
                             meas: dict, parked: bool = False) -> np.ndarray:
    """Supervisor state at t = 0: limits already active are armed silently (no events).

    ``parked``: the run starts with the turbine stopped (feathered, braked, disconnected);
    the stop counts as a low-wind stop below cut-in (or a cut-out above it) that happened long
    ago, so a restart needs no delay.
    """
    s = dict.fromkeys(SUP_STATES, 0.0)
    s.update(mode_e=1.0 if mode == "E" else 0.0, ael_on=1.0 if ael_on else 0.0, dfig_on=1.0,
             p_ael_ref=p_ael_ref, t_last=-1e9, t_ael=-1e9, ov_t=-1.0,
             p_prev=meas["p_dfig_pu"], v_f=meas["v_wind_mps"], t_stop=-1e9, p_lim=P_LIM_OFF,
             t_ready=-1e9, w_prev=meas["omega_pu"], p_aero=meas["p_dfig_pu"],
             p_msc_max=P_LIM_OFF)
    if parked:
        beta = p.turbine.pitch_max
        code = 1.0 if meas["v_wind_mps"] > p.envelope.v_cut_out else 2.0
        s.update(mode_e=1.0, ael_on=0.0, dfig_on=0.0, p_ael_ref=0.0, stop=1.0, stop_code=code,
                 beta_floor=beta, beta_ext=beta, brake_on=1.0)
    for key, (on, _) in _limit_bounds(p).items():
        s[key] = 1.0 if on(meas) else 0.0
    return np.array([s[k] for k in SUP_STATES], dtype=float)


def _envelope_events(t: float, prev, cur, idx, env) -> list[Event]:
    """Events of the shutdown / restart sequence between two supervisor states."""
    out = []
    st0, st1 = prev[idx["stop"]], cur[idx["stop"]]
    code = int(round(cur[idx["stop_code"]]))
    v_f = cur[idx["v_f"]]
    if st0 < 0.5 <= st1 and code == 1:
        out.append(Event(t, "cut_out", f"filtered wind {v_f:.2f} m/s above {env.v_cut_out:g} m/s"))
        out.append(Event(t, "shutdown", "cut-out: electrolyzer ramp-down, then feather"))
    elif st0 < 0.5 <= st1 and code == 2:
        out.append(Event(t, "shutdown", f"below cut-in: filtered wind {v_f:.2f} m/s under "
                         f"{env.v_cut_in:g} m/s; electrolyzer ramp-down, then feather"))
    elif st0 < 0.5 <= st1 and code == 3:
        out.append(Event(t, "shutdown", "trip: feather at once, brake"))
    elif st0 < 0.5 <= st1 and code == 4:
        out.append(Event(t, "shutdown", "stop command: electrolyzer ramp-down, then feather"))
    if prev[idx["brake_on"]] < 0.5 < cur[idx["brake_on"]]:
        out.append(Event(t, "shutdown", "parked: feathered, brake on"))
    if st0 < 1.5 < st1:
        if code == 2:
            out.append(Event(t, "cut_in", f"filtered wind {v_f:.2f} m/s above "
                             f"{env.v_cut_in + env.v_cut_in_hyst:g} m/s"))
        elif code == 4:
            out.append(Event(t, "restart", "stop command withdrawn"))
        else:
            out.append(Event(t, "restart", f"filtered wind {v_f:.2f} m/s back below "
                             f"{env.v_cut_out - env.v_cut_out_hyst:g} m/s"))
        out.append(Event(t, "restart", "brake released, pitch to fine"))
    if st0 > 1.5 and st1 < 0.5:
        out.append(Event(t, "restart", "generator connected, E-mode"))
    return out


def _idle_events(t: float, prev: float, cur: float, stop: float) -> list[Event]:
    """Events of the pitch-to-idle policy between two samples of the ``idle`` state."""
    if stop > 0.5 or round(prev) == round(cur):
        return []
    what = {round(IDLE_HELD): "electrolyzer off: pitch to idle",
            round(IDLE_RESTART): "restart: pitch follows the load down to fine",
            0: "pitch back to fine"}[round(cur)]
    return [Event(t, "idle", what)]


def _off_reason(cur, idx, stopping: bool, t: float) -> str:
    """Detail of an ``ael_off`` event from the recorded ``off_code`` and ``t_ready``."""
    code = cur[idx["off_code"]]
    if stopping or abs(code - OFF_SHUTDOWN) < 0.5:
        why = "shutdown: minimum load reached"
    elif abs(code - OFF_STALL) < 0.5:
        why = "danger: stall at omega_A (before the minimum on time or above the allowance)"
    elif abs(code - OFF_EXTERNAL) < 0.5:
        why = "external setpoint"
    else:
        why = "P_MPPT below minimum load"
    hold = cur[idx["t_ready"]] - t
    return why + (f"; restart held {hold:.0f} s" if hold > 1e-6 else "")


def decode_events(t_s: np.ndarray, S: np.ndarray, p: SystemParams | None = None) -> list[Event]:
    """Events from recorded supervisor states ``S`` (samples x :data:`SUP_STATES`); ``p``
    (for the envelope's speeds in the details) defaults to the base set."""
    if p is None:
        from ..params import load_params

        p = load_params()
    env = p.envelope
    idx = {k: i for i, k in enumerate(SUP_STATES)}
    events: list[Event] = []
    prev = S[0]
    for k in range(1, len(t_s)):
        cur, t = S[k], round(float(t_s[k]), 9)
        if prev[idx["trip_code"]] > 0.5 > cur[idx["trip_code"]]:
            what = ("emergency stop" if int(round(prev[idx["trip_code"]])) == _ESTOP
                    else "trip")
            events.append(Event(t, "restart", f"{what} cleared {p.protection.t_reset:g} s after "
                                "it, rotor parked: restart when the wind is in the envelope"))
        if prev[idx["trip_code"]] < 0.5 < cur[idx["trip_code"]] \
                and int(round(cur[idx["trip_code"]])) == _ESTOP:
            events.append(Event(t, "shutdown", "emergency stop: generator and electrolyzer "
                                "off, feather at once, brake"))
            if prev[idx["ael_on"]] > 0.5:
                events.append(Event(t, "ael_off", "emergency stop"))
            prev = cur
            continue
        if prev[idx["trip_code"]] < 0.5 < cur[idx["trip_code"]]:
            why = _TRIPS.get(int(round(cur[idx["trip_code"]])), "protection")
            events.append(Event(t, "trip", why))
            if prev[idx["ael_on"]] > 0.5:
                events.append(Event(t, "ael_off", f"trip: {why}"))
            events += _envelope_events(t, prev, cur, idx, env)
            prev = cur
            continue
        events += _envelope_events(t, prev, cur, idx, env)
        for key, name in _LIMITS:
            if prev[idx[key]] < 0.5 < cur[idx[key]] and cur[idx["stop"]] < 0.5:
                events.append(Event(t, "limit", name))
        if prev[idx["mode_e"]] < 0.5 < cur[idx["mode_e"]]:
            code = int(round(cur[idx["cond_code"]]))
            names = (*CONDITIONS, "shutdown", "reserve")
            reason = ",".join(n for b, n in zip((1, 2, 4, _SHUTDOWN_BIT, _RESERVE_BIT), names,
                                                strict=True)
                              if code & b)
            events.append(Event(t, "mode", f"N->E: {reason}"))
        elif prev[idx["mode_e"]] > 0.5 > cur[idx["mode_e"]]:
            events.append(Event(t, "mode", "E->N: eqs. 8-9 hold"))
        stopping = cur[idx["stop"]] > 0.5 or prev[idx["stop"]] > 0.5
        if prev[idx["ael_on"]] < 0.5 < cur[idx["ael_on"]]:
            events.append(Event(t, "ael_on", "P_MPPT above minimum load"))
        elif prev[idx["ael_on"]] > 0.5 > cur[idx["ael_on"]]:
            events.append(Event(t, "ael_off", _off_reason(cur, idx, stopping, t)))
        events += _idle_events(t, prev[idx["idle"]], cur[idx["idle"]], cur[idx["stop"]])
        prev = cur
    return events
