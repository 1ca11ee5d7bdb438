"""Schedulers driving the closed-loop simulator ("scheduler in the loop").

Every scheduler step (``scheduler.dt_s``) the runner measures the simulated plant (rotor speed,
electrolyzer power and connection, wind), asks ``scheduler.step(state, forecast)`` for a
:class:`~swse_opt.scheduling.types.Setpoint` and holds it over the next step as external
references of the closed loop (:data:`swse_opt.simulation.supervisor.EXTERNAL`): the IPBC runs
its power-current controller on ``p_ael_ref_pu`` and the DFIG holds the bus on the
load-following droop, i.e. it delivers ``p_dfig_ref_pu`` (the electrolyzer power plus the chain
losses) taken from the rotor, the only buffer; the scheduler's curtailment pitch is a floor
under the overspeed pitch controller. The central controller's own N/E logic is off, the
protection stays on. :func:`compare_in_the_loop` sets the result next to the paper's built-in
N/E logic on the same wind.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..components.rotor import aero_pu
from ..errors import SchedulerError
from ..params import SystemParams, load_params
from ..progress import StepProgress
from ..simulation import SimulationResult, build_closed_loop, initial_state, simulate
from ..simulation.result import Event
from ..simulation.run import Stepper, Trajectory, build_stepper
from ..simulation.scenario import Scenario
from ..steady.operating_point import operating_point
from .bound import clairvoyant_bound
from .forecast import perfect_forecast, persistence_forecast
from .result import ScheduleTotals, plot_schedule, plot_title, schedule_totals
from .types import PlantState, Setpoint

__all__ = ["InTheLoopResult", "run_in_the_loop", "compare_in_the_loop", "step_winds",
           "STEP_WIND_POINTS", "local_danger", "PROTECTION_CHECK_SAMPLES"]


@dataclass(frozen=True)
class InTheLoopResult:
    """A closed-loop run driven by a scheduler.

    Attributes
    ----------
    simulation : SimulationResult
        The simulated trajectory (all closed-loop signals and protection/limit events).
    t_setpoint_s : ndarray
        Times of the scheduler decisions (s).
    setpoints : list of Setpoint
    scheduler : str
    step_winds_mps : ndarray or None
        The wind of each decision's step the scheduler was told (m/s, :func:`step_winds`).
    """

    simulation: SimulationResult
    t_setpoint_s: np.ndarray
    setpoints: list
    scheduler: str
    params: SystemParams | None = None
    limits: object = None
    bound: object = None
    p0_pu: float = 0.0
    on0: bool = False
    step_winds_mps: np.ndarray | None = None
    """The wind of each decision's step the scheduler was told (m/s, :func:`step_winds`)."""

    @property
    def complete(self) -> bool:
        """False when the run was interrupted (Ctrl-C): the result holds what was simulated."""
        return self.simulation.complete

    @property
    def incomplete_note(self) -> str | None:
        """``"incomplete: interrupted at t = ... s"`` (or why the simulation ended early), else
        None."""
        return self.simulation.incomplete_note

    @property
    def dt_s(self) -> float:
        """Scheduler step (s)."""
        t = self.t_setpoint_s
        return float(t[1] - t[0]) if t.size > 1 else float(self.limits.dt_s)

    @property
    def totals(self) -> ScheduleTotals:
        """The :class:`~.result.ScheduleTotals` of ``swse-opt schedule``, for the simulated plant.

        Hydrogen, energy and curtailment (energy the pitch shed: fine-pitch aerodynamic power
        minus the actual one at the simulated speed) come from the simulation; starts, stops,
        limit violations, fallbacks (with their reasons) and solve times from the setpoints;
        balance violations are decisions whose step ended below omega_B while on. The bound is
        the clairvoyant optimum of the *scheduling* model on the same wind (the simulated plant
        may differ from it by a few %).
        """
        sim, sps = self.simulation, self.setpoints
        s = sim.signals
        p = np.array([sp.p_ael_ref_pu for sp in sps], dtype=float)
        on = np.array([sp.ael_on for sp in sps], dtype=bool)
        t_end = self.t_setpoint_s + self.dt_s
        w_end = np.interp(t_end, sim.t_s, s["omega_pu"])
        shed = (aero_pu(self.params, s["omega_pu"], s["v_wind_mps"], 0.0)
                - aero_pu(self.params, s["omega_pu"], s["v_wind_mps"], s["beta"]))
        dt = np.diff(sim.t_s)
        curtailed = float(np.sum(0.5 * (shed[1:] + shed[:-1]) * dt))
        summ = sim.summary()
        return schedule_totals(
            self.params, self.limits, self.dt_s, p, on, [sp.status for sp in sps],
            [sp.message for sp in sps], [sp.solve_time_s for sp in sps], summ["h2_kg"],
            summ["e_ael_mwh"], max(curtailed, 0.0),
            int(np.sum((w_end < self.params.turbine.omega_B - 1e-6) & on)), 0, self.bound,
            self.p0_pu, self.on0)

    def plot(self, fig=None):
        """Wind, simulated powers with the scheduler's setpoint, speed and hydrogen against time
        (:func:`~.result.plot_schedule`)."""
        s, t = self.simulation.signals, self.simulation.t_s
        ref = [sp.p_ael_ref_pu if sp.ael_on else 0.0 for sp in self.setpoints]
        t_ref = np.r_[self.t_setpoint_s, self.t_setpoint_s[-1:] + self.dt_s]
        ref = np.r_[ref, ref[-1:]]
        return plot_schedule(fig, plot_title(f"{self.scheduler} in the loop", self.totals),
                             self.params, self.limits, (t, s["v_wind_mps"]),
                             {"p_ael (simulated)": (t, s["p_ael_pu"], False),
                              "p_dfig (simulated)": (t, s["p_dfig_pu"], False),
                              "p_ael setpoint": (t_ref, ref, True)},
                             (t, s["omega_pu"]), (t, s["h2_kg"]))

    def summary(self) -> dict:
        """Hydrogen (kg), electrolyzer starts/stops, changes of the scheduler's mode (N =
        tracking the MPPT power, E = curtailing / ramp-held / off), U_ac range (pu), limits
        reached, trips, fallbacks, infeasible instants and the scheduler's solve time (median,
        p95, ms)."""
        times = np.array([sp.solve_time_s for sp in self.setpoints]) * 1e3
        modes = sum(a.mode != b.mode for a, b in
                    zip(self.setpoints[:-1], self.setpoints[1:], strict=True))
        return _plant_summary(self.scheduler, self.simulation, modes,
                              fallbacks=sum(sp.status == "fallback" for sp in self.setpoints),
                              infeasible=sum(sp.status in ("infeasible-soft", "infeasible-safe")
                                             for sp in self.setpoints),
                              solve_ms=times)

    def setpoints_to_pandas(self):
        """Setpoints as a DataFrame (``t_s`` plus the :class:`Setpoint` fields)."""
        import pandas as pd

        rows = [{"t_s": t, **vars(sp)} for t, sp in zip(self.t_setpoint_s, self.setpoints,
                                                        strict=True)]
        return pd.DataFrame(rows)


def _plant_summary(method: str, sim: SimulationResult, mode_changes: int, fallbacks: int = 0,
                   infeasible: int = 0, solve_ms=()) -> dict:
    """One comparison row: what the simulated plant did plus the scheduler's bookkeeping."""
    s = sim.summary()
    solve_ms = np.asarray(solve_ms, float)
    return {"method": method, "h2_kg": s["h2_kg"], "ael_starts": len(sim.events_of("ael_on")),
            "ael_stops": len(sim.events_of("ael_off")), "mode_changes": int(mode_changes),
            "u_ac_min_pu": s["u_ac_min_pu"], "u_ac_max_pu": s["u_ac_max_pu"],
            "limits": ",".join(sorted({e.detail for e in sim.events_of("limit")})),
            "tripped": s["tripped"], "fallbacks": int(fallbacks),
            "infeasible_instants": int(infeasible),
            "solve_ms_median": float(np.median(solve_ms)) if solve_ms.size else float("nan"),
            "solve_ms_p95": float(np.percentile(solve_ms, 95)) if solve_ms.size
            else float("nan")}


def _forecast(kind, v_sched: np.ndarray, j: int, n: int) -> np.ndarray:
    if isinstance(kind, str) and kind == "perfect":
        return perfect_forecast(v_sched, j, n)
    if isinstance(kind, str) and kind == "persistence":
        return persistence_forecast(v_sched, j, n)
    raise SchedulerError(f"forecast must be 'perfect' or 'persistence', got {kind!r}")


#: Points per scheduler step over which :func:`step_winds` averages the wind.
STEP_WIND_POINTS = 50
#: Supervisory samples between two of the runner's :func:`local_danger` checks while on.
PROTECTION_CHECK_SAMPLES = 5


def step_winds(wind, dt_s: float, n: int, kind: str = "perfect") -> np.ndarray:
    """The wind a scheduler's step stands for: the energy-equivalent mean over the step (m/s).

    The scheduling plant holds one wind over each step, and the rotor takes ``v^3`` from it; the
    held value that gives the step's aerodynamic energy (at a fixed tip-speed ratio) is the
    cube-root mean ``(mean v^3)^(1/3)`` of the true wind over the step, not its sample at the
    step's start (which misses the turbulence within the step by up to a third of the power on
    a 1-s step). ``"perfect"``: entry ``j`` averages over ``[j dt, (j + 1) dt]``, the step ahead;
    ``"persistence"``: over the step just past, ``[(j - 1) dt, j dt]`` (an anemometer averaged
    over the last step; the first entry is the sample at 0).

    Parameters
    ----------
    wind : WindSeries
    dt_s : float
        Scheduler step (s).
    n : int
        Entries.
    kind : {"perfect", "persistence"}

    Returns
    -------
    ndarray
        ``n`` wind speeds (m/s).
    """
    if not (isinstance(kind, str) and kind in ("perfect", "persistence")):
        raise SchedulerError(f"forecast must be 'perfect' or 'persistence', got {kind!r}")
    off = 0.0 if kind == "perfect" else -1.0
    u = np.linspace(0.0, 1.0, STEP_WIND_POINTS + 1)
    tt = (np.arange(n)[:, None] + off + u[None, :]) * dt_s
    v3 = np.maximum(np.asarray(wind.at(np.maximum(tt, 0.0)), dtype=float), 0.0) ** 3
    mean = np.sum(0.5 * (v3[:, 1:] + v3[:, :-1]), axis=1) / STEP_WIND_POINTS
    return np.cbrt(mean)


def run_in_the_loop(params: SystemParams | str, wind, scheduler, t_end: float | None = None,
                    forecast: str = "perfect", progress: bool = False,
                    stepper: Stepper | None = None, bound: bool = True,
                    fidelity: str = "reduced") -> InTheLoopResult:
    """Drive the closed-loop simulator with ``scheduler``'s setpoints.

    Parameters
    ----------
    params : SystemParams or str
    wind : WindSeries
        True wind (m/s) seen by the simulated turbine.
    scheduler : Scheduler
        Any :class:`swse_opt.scheduling.scheduler.Scheduler`; its ``dt_s`` must be a multiple of the
        supervisory sample.
    t_end : float, optional
        Run length (s); default the end of the wind series.
    forecast : {"perfect", "persistence"}
        What the scheduler is told about the wind ahead (sampled at its ``dt_s``).
    progress : bool
        tqdm progress bar over the scheduler steps.
    stepper : Stepper, optional
        Prebuilt stepper for ``params``.
    bound : bool
        Compute the clairvoyant bound of the scheduling model on the same wind (for
        ``totals.bound_pct``).
    fidelity : {"reduced", "full"}
        Closed-loop model (ignored when ``stepper`` is given).

    Returns
    -------
    InTheLoopResult
        After Ctrl-C (``KeyboardInterrupt``) what was simulated, ``complete=False`` (no bound
        is computed then).
    """
    p = params if isinstance(params, SystemParams) else load_params(params)
    dt = p.supervisor.sample
    per = int(round(scheduler.dt_s / dt))
    if per < 1 or abs(per * dt - scheduler.dt_s) > 1e-9:
        raise SchedulerError(f"scheduler step {scheduler.dt_s} s is not a multiple of the "
                         f"supervisory sample {dt} s")
    t_end = float(wind.t_s[-1]) if t_end is None else float(t_end)
    n_sched = int(np.floor(t_end / scheduler.dt_s + 1e-9))
    n = n_sched * per
    st = stepper or build_stepper(p, fidelity)
    t = np.arange(n + 1) * dt
    v = np.asarray(wind.at(t), dtype=float)
    n_fc = int(getattr(scheduler, "forecast_steps", scheduler.n_horizon))
    v_sched = step_winds(wind, scheduler.dt_s, n_sched + n_fc, forecast)
    # start from the built-in steady state at the first wind; from the first sample on the
    # scheduler's references take over (E-mode structure)
    op0 = operating_point(p, float(v[0]), mode="auto")
    x0, inp0 = initial_state(st.model, p, float(v[0]), op0.mode)
    tr = Trajectory.start(st, t, v, x0, inp0, op0.mode)
    start = getattr(scheduler, "start_run", None)
    if start is not None:
        start(forecast, closed_loop=True)
    else:
        scheduler.reset()
    setpoints, t_sp = [], []
    t0 = time.perf_counter()
    on = op0.p_ael_pu > 0
    meas0 = tr.measured(0)
    p0, on0 = (float(meas0["p_ael_pu"]), True) if on else (0.0, False)
    complete = True
    stops: list = []
    with StepProgress(n_sched, f"{scheduler.name} in the loop", progress) as bar:
        try:
            _drive(scheduler, tr, forecast, v_sched, n_fc, t, v, per, n_sched, on, setpoints,
                   t_sp, bar, stops)
        except KeyboardInterrupt:   # keep what was simulated; the result says it is incomplete
            complete = False
            n_done = -(-tr.k // per)   # decisions whose step was (partly) simulated
            del setpoints[n_done:]
            del t_sp[n_done:]
    res = tr.result(f"{scheduler.name}-in-the-loop", time.perf_counter() - t0, complete=complete)
    _mark_protection_stops(res, stops)
    b = None
    if bound and setpoints and complete:
        v_true = v_sched if forecast == "perfect" else step_winds(wind, scheduler.dt_s,
                                                                 len(setpoints))
        b = clairvoyant_bound(p, v_true[:len(setpoints)], scheduler.dt_s,
                              omega0_pu=float(meas0["omega_pu"]), p0_pu=p0, on0=on0,
                              limits=scheduler.limits)
    return InTheLoopResult(res, np.array(t_sp), setpoints, scheduler.name, p, scheduler.limits,
                           b, p0, on0, v_sched[:len(setpoints)])


def local_danger(params: SystemParams, meas: dict) -> str:
    """Why the runner stops an electrolyzer at once, between two decisions, or ``""``.

    *Stall*: the speed at or below ``omega_A``, where the tracking curve delivers nothing and
    the generator's output fades to zero at ``0.9 omega_A``: an electrolyzer still drawing its
    setpoint then empties the small DC node (the bus fell from 1.05 to 0.39 pu in 0.6 s on
    the 60 % plant's turbulent wind, before the next decision could stop it).
    *Undervoltage*: ``U_ac`` below ``grid.U_min`` (the IPBC's input undervoltage lockout).
    """
    g, t = params.grid, params.turbine
    u_min = g.U_min / g.U_rated
    if meas["omega_pu"] <= t.omega_A:
        return f"stall: {meas['omega_pu']:.4g} pu <= omega_A = {t.omega_A:.4g} pu"
    if meas["u_ac_pu"] < u_min:
        return f"undervoltage: U_ac = {meas['u_ac_pu']:.4g} pu < U_min = {u_min:.4g} pu"
    return ""


def _drive(scheduler, tr, forecast, v_sched, n_fc, t, v, per, n_sched, on, setpoints, t_sp,
           bar, protection_stops) -> None:
    """The decision loop of :func:`run_in_the_loop`, appending to ``setpoints`` / ``t_sp``.

    In a :func:`local_danger` the electrolyzer is not connected whatever the setpoint says, and
    within each step it is stopped at once (checked every :data:`PROTECTION_CHECK_SAMPLES`
    samples); each stop appends ``(t_s, reason)`` to ``protection_stops``."""
    dwell = 10 ** 9
    p = scheduler.params
    for j in range(n_sched):
        k = j * per
        meas = tr.measured(k)
        state = PlantState(t_s=float(t[k]), omega_pu=meas["omega_pu"],
                           p_ael_pu=meas["p_ael_pu"], ael_on=bool(on),
                           v_wind_mps=float(v[k]), steps_in_state=dwell)
        sp: Setpoint = scheduler.step(state, _forecast(forecast, v_sched, j, n_fc))
        setpoints.append(sp)
        t_sp.append(float(t[k]))
        want = bool(sp.ael_on)
        why = local_danger(p, meas) if want else ""
        if why:           # not connected (or kept) in a danger, whatever the setpoint says
            if on:
                protection_stops.append((float(t[k]), why))
            want = False
        dwell = dwell + 1 if want == bool(on) else 1
        on = want
        ext = (1.0, sp.p_ael_ref_pu if on else 0.0, 1.0 if on else 0.0, sp.beta_ref_deg)
        done = 0
        while done < per:
            m = min(PROTECTION_CHECK_SAMPLES, per - done) if on else per - done
            if not tr.advance(m, (0.0, 0.0), ext):
                return
            done += m
            why = local_danger(p, tr.measured(tr.k)) if on else ""
            if why:
                protection_stops.append((float(t[tr.k]), why))
                on, dwell = False, 0
                ext = (1.0, 0.0, 0.0, sp.beta_ref_deg)
        bar.advance()


def _mark_protection_stops(sim: SimulationResult, stops) -> None:
    """Give the ``ael_off`` events of the runner's protection stops their reason."""
    for t_stop, why in stops:
        for i, e in enumerate(sim.events):
            if e.kind == "ael_off" and t_stop - 1e-9 <= e.t_s <= t_stop + 0.05:
                sim.events[i] = Event(e.t_s, "ael_off", f"protection: {why}")
                break
        else:
            sim.events.append(Event(t_stop, "ael_off", f"protection: {why}"))
    sim.events.sort(key=lambda e: e.t_s)


def compare_in_the_loop(params: SystemParams | str, wind, schedulers, t_end=None,
                        forecast: str = "perfect"):
    """Each scheduler in the loop next to the paper's built-in N/E logic on the same wind.

    Returns
    -------
    pandas.DataFrame
        One row per method (``"paper N/E logic"`` first) with the columns of
        :meth:`InTheLoopResult.summary`.
    """
    import pandas as pd

    p = params if isinstance(params, SystemParams) else load_params(params)
    t_end = float(wind.t_s[-1]) if t_end is None else float(t_end)
    st = Stepper.build(build_closed_loop(p), p.supervisor.sample)
    sc = Scenario(name="paper-logic", description="built-in N/E logic", params=p.name,
                  t_end=t_end, ramp_limit=True, mode_switching=True, wind=wind)
    base = simulate(p, sc, stepper=st)
    rows = [_plant_summary("paper N/E logic", base, len(base.events_of("mode")))]
    for sched in schedulers:
        rows.append(run_in_the_loop(p, wind, sched, t_end, forecast, stepper=st,
                                    bound=False).summary())
    return pd.DataFrame(rows)
