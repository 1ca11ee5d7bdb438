"""The central controller of paper Fig. 8 and the protection, as a discrete-time CasADi function.

Evaluated once per supervisory sample on the measured outputs, it updates its own state and the
piecewise-constant inputs of the plant. Being symbolic, it runs inside the same compiled
``mapaccum`` call as the plant integration, so a whole run costs a few CasADi calls; events are
decoded afterwards from the recorded supervisor states (:func:`decode_events`).

Mode logic (eqs. 8-10): N -> E as soon as any E-mode condition holds (electrolyzer full, MPPT
power below its minimum, ramp violated); E -> N only when none holds with the hysteresis margin
``[supervisor] hysteresis``; both only after the minimum dwell time since the last change. With
``switching = 0`` (paper case 3) the mode never changes.

E-mode electrolyzer reference: ``min(P_rated, P_avail)``, ramp-limited by eq. (14) when the ramp
limit is on; 0 (disconnected) when the MPPT power is below the minimum load.

Protection (latched): AC overvoltage above ``U_trip`` for ``t_trip`` and rotor overspeed above
``omega_trip`` trip both the DFIG and the electrolyzer (blackout).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..components.losses import ael_power_from_dfig_pu
from ..params import SystemParams
from ..steady.modes import CONDITIONS, ael_limits_pu, mode_flags, ramp_limit_pu_s
from .closed_loop import SUPERVISORY_INPUTS
from .result import Event

__all__ = ["SUP_STATES", "MEASURED", "EXTERNAL", "supervisor_function", "plant_inputs",
           "initial_supervisor_state", "decode_events"]

SUP_STATES = ("mode_e", "ael_on", "dfig_on", "p_ael_ref", "beta_ext", "t_last", "t_ael",
              "ov_t", "p_prev", "f_omega", "f_wmin", "f_ael", "f_umax", "trip_code",
              "cond_code")
EXTERNAL = ("use_ext", "p_ael_ext", "ael_on_ext", "beta_ext")
"""External references (a scheduler in the loop): with ``use_ext = 1`` the electrolyzer
follows ``p_ael_ext`` in power-current control, the DFIG holds the bus on the droop (the E-mode
structure), no mode logic runs; protection stays active."""
MEASURED = ("omega_pu", "p_dfig_pu", "p_mppt_pu", "p_ael_pu", "u_ac_pu")
_TRIPS = {1: "overvoltage", 2: "overspeed"}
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


def supervisor_function(p: SystemParams) -> ca.Function:
    """``sup(s, meas, t, flags, ext) -> s_next`` for one supervisory sample.

    Parameters of the returned function: ``s`` supervisor state (:data:`SUP_STATES`), ``meas``
    measured outputs at time ``t`` (:data:`MEASURED`), ``t`` (s), ``flags = [ramp_on,
    switching]``, ``ext`` external references (:data:`EXTERNAL`).
    """
    s_sym = ca.SX.sym("s", len(SUP_STATES))
    m_sym = ca.SX.sym("m", len(MEASURED))
    t = ca.SX.sym("t")
    fl = ca.SX.sym("flags", 2)
    ext_sym = ca.SX.sym("ext", len(EXTERNAL))
    ext = dict(zip(EXTERNAL, ca.vertsplit(ext_sym), strict=True))
    use_ext = ext["use_ext"] > 0.5
    ramp_on, switching = fl[0], fl[1]
    s = dict(zip(SUP_STATES, ca.vertsplit(s_sym), strict=True))
    m = dict(zip(MEASURED, ca.vertsplit(m_sym), strict=True))
    sup, pr = p.supervisor, p.protection
    dt = sup.sample
    p_min, p_rated = ael_limits_pu(p)
    live = s["dfig_on"] > 0.5

    # protection
    over = m["u_ac_pu"] > pr.U_trip
    ov_t = ca.if_else(over, ca.if_else(s["ov_t"] < 0, 0.0, s["ov_t"] + dt), -1.0)
    trip_ov = ov_t >= pr.t_trip - 1e-9
    trip_os = m["omega_pu"] > pr.omega_trip
    trip = ca.logic_and(live, ca.logic_or(trip_ov, trip_os))
    run = ca.logic_and(live, ca.logic_not(trip))

    # limit flags with hysteresis
    flags = {}
    for key, (on, off) in _limit_bounds(p).items():
        flags[key] = ca.if_else(on(m), 1.0, ca.if_else(off(m), 0.0, s[key]))

    # mode logic, Fig. 8
    dp = (m["p_dfig_pu"] - s["p_prev"]) / dt
    c = mode_flags(m["p_mppt_pu"], p, dp, ramp_on)
    cm = mode_flags(m["p_mppt_pu"], p, dp, ramp_on, sup.hysteresis)
    any_c = ca.logic_or(ca.logic_or(c[0], c[1]), c[2])
    any_cm = ca.logic_or(ca.logic_or(cm[0], cm[1]), cm[2])
    dwell_ok = t - s["t_last"] >= sup.dwell - 1e-9
    is_e = s["mode_e"] > 0.5
    switching = switching * ca.logic_not(use_ext)
    to_e = switching * ca.logic_and(ca.logic_and(ca.logic_not(is_e), any_c), dwell_ok)
    to_n = switching * ca.logic_and(ca.logic_and(is_e, dwell_ok), ca.logic_not(any_cm))
    mode_e = ca.if_else(to_e, 1.0, ca.if_else(to_n, 0.0, s["mode_e"]))
    changed = ca.logic_or(to_e, to_n)

    # electrolyzer reference and connection
    ref0 = ca.if_else(to_e, m["p_ael_pu"], s["p_ael_ref"])
    p_avail = ael_power_from_dfig_pu(m["p_mppt_pu"], p.losses)
    in_e = mode_e > 0.5
    # connection with hysteresis and a minimum off time, so a rotor recovering from a lull
    # does not chatter the electrolyzer on and off
    was_on = s["ael_on"] > 0.5
    may_start = ca.logic_and(p_avail >= p_min + sup.hysteresis,
                             t - s["t_ael"] >= sup.dwell - 1e-9)
    want_on = ca.if_else(in_e, ca.if_else(was_on, p_avail >= p_min, may_start), 1.0)
    target = ca.if_else(want_on, ca.fmin(p_rated, p_avail), 0.0)
    step = ramp_limit_pu_s(p) * dt
    limited = ca.fmin(ca.fmax(target, ref0 - step), ref0 + step)
    target = ca.if_else(ramp_on > 0.5, limited, target)
    p_ref = ca.if_else(in_e, target, m["p_ael_pu"])
    ext_on = ext["ael_on_ext"] > 0.5
    mode_e = ca.if_else(use_ext, 1.0, mode_e)
    p_ref = ca.if_else(use_ext, ext["p_ael_ext"] * ext_on, p_ref)

    want_on = ca.if_else(use_ext, ext_on, want_on)
    code = c[0] * 1 + c[1] * 2 + c[2] * 4
    new = {
        "mode_e": mode_e, "ael_on": want_on, "dfig_on": 1.0, "p_ael_ref": p_ref,
        "beta_ext": ca.if_else(use_ext, ext["beta_ext"], 0.0),
        "t_last": ca.if_else(changed, t, s["t_last"]), "ov_t": ov_t, "p_prev": m["p_dfig_pu"],
        "t_ael": ca.if_else((want_on > 0.5) != was_on, t, s["t_ael"]),
        **flags, "trip_code": 0.0, "cond_code": ca.if_else(to_e, code, 0.0),
    }
    tripped = dict(s, dfig_on=0.0, ael_on=0.0, ov_t=ov_t, beta_ext=0.0,
                   trip_code=ca.if_else(trip_ov, 1.0, 2.0))
    out = []
    for k in SUP_STATES:
        out.append(ca.if_else(run, new[k], ca.if_else(trip, tripped[k], s[k])))
    return ca.Function("supervisor", [s_sym, m_sym, t, fl, ext_sym], [ca.vertcat(*out)],
                       ["s", "meas", "t", "flags", "ext"], ["s_next"])


def plant_inputs(v_wind, s, ramp_on) -> list:
    """Plant inputs (:data:`SUPERVISORY_INPUTS` order) from the wind (m/s), the supervisor
    state ``s`` (sequence in :data:`SUP_STATES` order; numbers or CasADi) and ``ramp_on``."""
    si = dict(zip(SUP_STATES, s, strict=True))
    vals = {"v_wind": v_wind, "ramp_on": ramp_on,
            **{k: si[k] for k in ("mode_e", "ael_on", "dfig_on", "p_ael_ref", "beta_ext")}}
    return [vals[k] for k in SUPERVISORY_INPUTS]


def initial_supervisor_state(p: SystemParams, mode: str, ael_on: bool, p_ael_ref: float,
                             meas: dict) -> np.ndarray:
    """Supervisor state at t = 0: limits already active are armed silently (no events)."""
    s = dict.fromkeys(SUP_STATES, 0.0)
    s.update(mode_e=1.0 if mode == "E" else 0.0, ael_on=1.0 if ael_on else 0.0, dfig_on=1.0,
             p_ael_ref=p_ael_ref, t_last=-1e9, t_ael=-1e9, ov_t=-1.0,
             p_prev=meas["p_dfig_pu"])
    for key, (on, _) in _limit_bounds(p).items():
        s[key] = 1.0 if on(meas) else 0.0
    return np.array([s[k] for k in SUP_STATES], dtype=float)


def decode_events(t_s: np.ndarray, S: np.ndarray) -> list[Event]:
    """Events from recorded supervisor states ``S`` (samples x :data:`SUP_STATES`)."""
    idx = {k: i for i, k in enumerate(SUP_STATES)}
    events: list[Event] = []
    prev = S[0]
    for k in range(1, len(t_s)):
        cur, t = S[k], round(float(t_s[k]), 9)
        if prev[idx["dfig_on"]] > 0.5 and cur[idx["dfig_on"]] < 0.5:
            why = _TRIPS.get(int(round(cur[idx["trip_code"]])), "protection")
            events.append(Event(t, "trip", why))
            if prev[idx["ael_on"]] > 0.5:
                events.append(Event(t, "ael_off", f"trip: {why}"))
            prev = cur
            continue
        for key, name in _LIMITS:
            if prev[idx[key]] < 0.5 and cur[idx[key]] > 0.5:
                events.append(Event(t, "limit", name))
        if prev[idx["mode_e"]] < 0.5 < cur[idx["mode_e"]]:
            code = int(round(cur[idx["cond_code"]]))
            reason = ",".join(n for b, n in zip((1, 2, 4), CONDITIONS, strict=True) if code & b)
            events.append(Event(t, "mode", f"N->E: {reason}"))
        elif prev[idx["mode_e"]] > 0.5 > cur[idx["mode_e"]]:
            events.append(Event(t, "mode", "E->N: eqs. 8-9 hold"))
        if prev[idx["ael_on"]] < 0.5 < cur[idx["ael_on"]]:
            events.append(Event(t, "ael_on", "P_MPPT above minimum load"))
        elif prev[idx["ael_on"]] > 0.5 > cur[idx["ael_on"]]:
            events.append(Event(t, "ael_off", "P_MPPT below minimum load"))
        prev = cur
    return events
