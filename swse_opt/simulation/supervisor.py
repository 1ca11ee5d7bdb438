"""The central controller of paper Fig. 8 and the protection, evaluated at each supervisory sample.

Mode logic (eqs. 8-10): N -> E as soon as any E-mode condition holds (electrolyzer full, MPPT
power below its minimum, ramp violated); E -> N only when none holds with the hysteresis margin
and the minimum dwell time has passed since the last change. A blocked central controller
(``mode_switching = false``, paper case 3) never changes mode.

E-mode electrolyzer reference: ``min(P_rated, P_avail)`` ramp-limited by eq. (14) when the ramp
limit is on; 0 (disconnected) when the MPPT power is below the minimum load.

Protection: AC overvoltage above ``U_trip`` for ``t_trip`` and rotor overspeed above
``omega_trip`` trip both the DFIG and the electrolyzer (blackout, latched).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..components.losses import ael_power_from_dfig_pu
from ..params import SystemParams
from ..steady.modes import ael_limits_pu, mode_conditions, ramp_limit_pu_s
from .result import Event

__all__ = ["Supervisor", "SupervisorInputs"]


@dataclass
class SupervisorInputs:
    """Piecewise-constant inputs handed to the plant for the next sample."""

    mode_e: float = 0.0
    ael_on: float = 1.0
    dfig_on: float = 1.0
    ramp_on: float = 0.0
    p_ael_ref: float = 0.0


@dataclass
class Supervisor:
    """Sampled central controller and protection with its event log."""

    p: SystemParams
    ramp_limit: bool
    mode_switching: bool
    inputs: SupervisorInputs = field(default_factory=SupervisorInputs)
    events: list = field(default_factory=list)
    mode: str = "N"
    _t_last_change: float = -1e9
    _ov_since: float | None = None
    _prev_p_dfig: float | None = None
    _flags: dict = field(default_factory=dict)

    def start(self, mode: str, ael_on: bool, p_ael_pu: float, meas: dict | None = None) -> None:
        """Set the initial mode and references; limits already active in the initial
        measurement ``meas`` are armed silently (no events at t = 0)."""
        if meas is not None:
            w_c, p_rated = self.p.turbine.omega_C, ael_limits_pu(self.p)[1]
            self._flags = {"omega": meas["omega"] >= w_c * (1 - 2e-3),
                           "ael_rated": meas["p_ael_pu"] >= p_rated * (1 - 1e-3),
                           "u_max": meas["u_ac_pu"] > self.p.grid.U_max / self.p.grid.U_rated}
        self.mode = mode
        self.inputs.mode_e = 1.0 if mode == "E" else 0.0
        self.inputs.ael_on = 1.0 if ael_on else 0.0
        self.inputs.ramp_on = 1.0 if self.ramp_limit else 0.0
        self.inputs.p_ael_ref = p_ael_pu

    def _event(self, t, kind, detail):
        self.events.append(Event(round(float(t), 9), kind, detail))

    def _edge(self, t, key, active, clear, detail):
        """Log a ``limit`` event when ``active`` becomes true; re-arm only once ``clear`` holds
        (a hysteresis band, so a signal hovering at its limit logs one event)."""
        if active and not self._flags.get(key, False):
            self._event(t, "limit", detail)
            self._flags[key] = True
        elif clear:
            self._flags[key] = False

    def update(self, t: float, meas: dict) -> SupervisorInputs:
        """Evaluate protection and mode logic at sample time ``t`` (s).

        Parameters
        ----------
        meas : dict
            Measured ``omega``, ``p_dfig_pu``, ``p_mppt_pu``, ``p_ael_pu``, ``u_ac_pu``.
        """
        p, s, inp = self.p, self.p.supervisor, self.inputs
        dt = s.sample
        if inp.dfig_on == 0.0:
            return inp
        # ---- protection
        pr = p.protection
        if meas["u_ac_pu"] > pr.U_trip:
            self._ov_since = t if self._ov_since is None else self._ov_since
            if t - self._ov_since >= pr.t_trip - 1e-12:
                return self._trip(t, "overvoltage")
        else:
            self._ov_since = None
        if meas["omega"] > pr.omega_trip:
            return self._trip(t, "overspeed")
        p_min, p_rated = ael_limits_pu(p)
        w_c, u_max = p.turbine.omega_C, p.grid.U_max / p.grid.U_rated
        self._edge(t, "omega", meas["omega"] >= w_c * (1 - 2e-3), meas["omega"] < 0.98 * w_c,
                   "omega_max")
        self._edge(t, "ael_rated", meas["p_ael_pu"] >= p_rated * (1 - 1e-3),
                   meas["p_ael_pu"] < 0.98 * p_rated, "p_ael_rated")
        self._edge(t, "u_max", meas["u_ac_pu"] > u_max, meas["u_ac_pu"] < u_max - 0.01,
                   "u_ac_max")
        # ---- mode logic (Fig. 8)
        dp = 0.0 if self._prev_p_dfig is None else (meas["p_dfig_pu"] - self._prev_p_dfig) / dt
        self._prev_p_dfig = meas["p_dfig_pu"]
        if self.mode_switching:
            cond = mode_conditions(meas["p_mppt_pu"], p, dp, self.ramp_limit)
            dwell_ok = t - self._t_last_change >= s.dwell - 1e-12
            if self.mode == "N" and cond and dwell_ok:
                self._set_mode(t, "E", ",".join(cond), meas)
            elif self.mode == "E" and dwell_ok and not mode_conditions(
                    meas["p_mppt_pu"], p, dp, self.ramp_limit, margin_pu=s.hysteresis):
                self._set_mode(t, "N", "eqs. 8-9 hold", meas)
        # ---- electrolyzer reference and connection
        p_avail = float(ael_power_from_dfig_pu(meas["p_mppt_pu"], p.losses))
        want_on = p_avail >= p_min if self.mode == "E" else True
        if self.mode == "E":
            target = min(p_rated, p_avail) if want_on else 0.0
            if self.ramp_limit:
                step = ramp_limit_pu_s(p) * dt
                target = min(max(target, inp.p_ael_ref - step), inp.p_ael_ref + step)
            inp.p_ael_ref = target
        else:
            inp.p_ael_ref = meas["p_ael_pu"]
        if want_on and inp.ael_on == 0.0:
            inp.ael_on = 1.0
            self._event(t, "ael_on", "P_MPPT above minimum load")
        elif not want_on and inp.ael_on == 1.0:
            inp.ael_on = 0.0
            self._event(t, "ael_off", "P_MPPT below minimum load")
        return inp

    def _set_mode(self, t, new, reason, meas):
        self._event(t, "mode", f"{self.mode}->{new}: {reason}")
        self.mode = new
        self._t_last_change = t
        self.inputs.mode_e = 1.0 if new == "E" else 0.0
        if new == "E":
            self.inputs.p_ael_ref = meas["p_ael_pu"]

    def _trip(self, t, why):
        self._event(t, "trip", why)
        self.inputs.dfig_on = 0.0
        if self.inputs.ael_on:
            self.inputs.ael_on = 0.0
            self._event(t, "ael_off", f"trip: {why}")
        return self.inputs
