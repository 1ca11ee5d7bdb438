"""The annual engine: a year at 1-s resolution on the scheduling plant with the scheduler in the
loop, the stack's temperature and degradation, in independent chunks.

Each second: the scheduler (:func:`swse_opt.scheduling.api.make_scheduler`, its public
``step(PlantState, forecast)``) decides, the warm-up load limit of the stack
(:mod:`.thermal`) clips the power, the scheduling plant
(:class:`swse_opt.scheduling.plant.SchedulingPlant`) advances the rotor and the pitch, the
stack's current, voltage, Faraday efficiency and hydrogen follow from the power at the stack
temperature, and the temperature takes one step of the lumped thermal model. Above the
turbine's cut-out (``[envelope] v_cut_out`` against the hourly mean, restart below
``v_cut_out - v_cut_out_hyst``) the turbine is parked: no wind reaches the rotor and the
electrolyzer is off.

Chunks and their boundary state
-------------------------------
The year is cut into chunks of ``chunk_hours`` (default 24). A chunk is simulated from
``warmup_s`` (default 3600 s) before its start, from a fixed initial state: rotor at the MPPT
equilibrium of the first wind sample, electrolyzer off and long off, stack temperature from a
cheap serial pass over the hourly data (:func:`hourly_temperature_estimate`: the stack on at the
steady available power whenever it exceeds the minimum load). The warm-up is simulated and
discarded. A chunk therefore depends only on the wind and the parameters, never on another
chunk: a run gives bitwise the same result serially, with ``jobs`` processes or with dask, and
a resumed run the same as an uninterrupted one. The price is that the state at a chunk start
is the warm-up's, not the previous chunk's end state: the rotor and on/off state forget their
past within minutes, the stack temperature within the cooling controller's minutes once the
stack is on, but a stopped stack cools with the 29-h time constant, so a chunk starting in a
long calm carries the estimate's temperature error (measured in ``tests/test_annual.py``:
hydrogen of two chunks against one continuous run).

Engines: ``engine="python"`` steps the scheduler object and :class:`SchedulingPlant` as
above (the reference, any scheduler); ``engine="compiled"`` runs the same second in one numba
kernel (:mod:`.kernel`: greedy with a perfect forecast and the analytic Cp), many times faster
(``docs/annual.md``), equal to the Python engine to rounding until a decision on its threshold
flips (``tests/test_annual_compiled.py``); ``"auto"`` (the default) takes the kernel where it
applies. With the kernel a serial run may carry the exact plant state from chunk to chunk
(``carry_state``: no warm-up, the state kept in the chunk files for ``--resume``).

Degradation is additive (:mod:`.degradation`): each chunk reports its operating hours, starts
and rainflow sum; the voltage rise over the year is accumulated hour by hour after all
chunks (:func:`swse_opt.annual.aggregate.combine`), and the hourly hydrogen is corrected for it
at the hour's power (the current falls by ``U / (U + dU)`` at a given power).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..components.chain_losses import ael_power_from_dfig_pu, dfig_power_for_ael_pu
from ..errors import InputError, SchedulerError
from ..memo import cached
from ..params import SystemParams, load_params
from ..power_curve_fit import model_power_curve
from ..progress import StepProgress
from ..scheduling.api import METHODS, make_scheduler
from ..scheduling.availability import available_at_speed_pu
from ..scheduling.forecast import forecaster
from ..scheduling.limits import limits_from_params
from ..scheduling.plant import SchedulingPlant, initial_pitch, planning_params, shaft_power_pu
from ..scheduling.types import PlantState
from ..steady.operating_point import turbine_equilibrium
from .aggregate import (
    CAUSES,
    SUM_COLUMNS,
    AnnualResult,
    combine,
    hourly_from_sums,
    hourly_from_trace,
)
from .degradation import DegradationParams, rainflow_damage
from .kernel import (
    DETAIL_FLAGS,
    DETAIL_FLOAT,
    compiled_support,
    hysteresis_mask,
    kernel_consts,
    rainflow_sum,
    simulate_seconds,
    stint_avail,
    wind_tables,
)
from .thermal import StackModel, ThermalParams, thermal_params, thermal_step
from .wind_year import DEFAULT_HUB_HEIGHT_M, WindYear, hourly_interp, turbulent_seconds

__all__ = ["AnnualConfig", "annual_config", "run_chunk", "run_annual", "hourly_temperature_estimate",
           "turbine_power_w", "parked_mask", "rotor_wind",
           "CAUSES", "chunk_plan", "ENGINES"]



@dataclass(frozen=True)
class AnnualConfig:
    """Everything a chunk needs (picklable, hashable into a run identity).

    Attributes
    ----------
    params : SystemParams
    scheduler : str
        ``greedy``, ``convex``, ``nmpc`` (any :data:`swse_opt.scheduling.api.METHODS`).
    v_hub_mps : tuple
        Hourly hub-height means (m/s).
    t_amb_C : tuple
        Hourly ambient temperature (degC).
    n_hours : int
        Hours to simulate (whole hours from the start of the record).
    chunk_hours, warmup_s : int
    seed : int
    turbulence : str or float
        IEC class or intensity (:func:`~.wind_year.turbulent_seconds`).
    hub_height_m : float
    standby : bool
        Hold a stopped stack in hot standby (``[electrolyzer.onoff] standby_frac`` of rating,
        drawn from the turbine when it can supply it) instead of letting it cool.
    thermal : ThermalParams
    degradation : DegradationParams
    forecast : str
        ``perfect`` or ``persistence``.
    T0_C : tuple
        Stack temperature at the start of each hour from the serial pass
        (:func:`hourly_temperature_estimate`), where each chunk's warm-up starts.
    engine : str
        ``python`` (the per-second loop of the scheduler objects, the reference) or
        ``compiled`` (:mod:`.kernel`: the greedy scheduler in one numba kernel).
    carry_state : bool
        Start each chunk from the previous chunk's end state (rotor, pitch, on/off and dwell,
        stack temperature), no warm-up: exact across chunk boundaries, serial only (compiled
        engine); False: independent chunks from their warm-up.
    scheduler_options : tuple
        ``(name, value)`` pairs passed to the scheduler (e.g. ``start_cost_kg``,
        ``cold_start_cost_kg``: :mod:`swse_opt.scheduling.start_price`); the scheduler reads
        the stack's thermal state (``PlantState.stack_hot``: at or above ``T_hot_C``).
    """

    params: SystemParams
    scheduler: str
    v_hub_mps: tuple
    t_amb_C: tuple
    n_hours: int
    chunk_hours: int = 24
    warmup_s: int = 3600
    seed: int = 0
    turbulence: object = "A"
    hub_height_m: float = DEFAULT_HUB_HEIGHT_M
    standby: bool = False
    thermal: ThermalParams | None = None
    degradation: DegradationParams = field(default_factory=DegradationParams)
    forecast: str = "perfect"
    T0_C: tuple = ()
    engine: str = "python"
    carry_state: bool = False
    scheduler_options: tuple = ()

    def identity(self) -> str:
        """Hash of the inputs that determine the result (resume refuses a different run)."""
        h = hashlib.sha256()
        for x in (self.params.name, repr(self.params), self.scheduler, self.v_hub_mps,
                  self.t_amb_C, self.n_hours, self.chunk_hours, self.warmup_s, self.seed,
                  self.turbulence, self.hub_height_m, self.standby, self.thermal,
                  self.degradation, self.forecast, self.engine, self.carry_state):
            h.update(repr(x).encode())
        if self.scheduler_options:
            h.update(repr(self.scheduler_options).encode())
        return h.hexdigest()[:16]


def chunk_plan(n_hours: int, chunk_hours: int, start_hour: int = 0) -> list[tuple[int, int]]:
    """``(first_hour, hours)`` of each chunk of the hours ``start_hour .. start_hour + n_hours``
    (chunks aligned to ``start_hour``)."""
    return [(start_hour + h, min(chunk_hours, n_hours - h)) for h in range(0, n_hours, chunk_hours)]


class _Curves:
    """Steady curves on a wind grid: the DFIG terminal power on the tracking curve
    (:func:`~swse_opt.power_curve_fit.model_power_curve`) and its electrolyzer side (shaft power
    with the generator losses, :func:`~swse_opt.scheduling.plant.shaft_power_pu`, through the
    planning chain losses): eq. 15's ``P_W^MPPT``."""

    def __init__(self, params: SystemParams, dv: float = 0.05, v_max: float = 40.0):

        pp = planning_params(params)
        self.v = np.arange(0.0, v_max + dv / 2, dv)
        self.term = np.asarray(model_power_curve(pp, self.v), dtype=float)
        shaft = np.asarray(shaft_power_pu(pp, self.term), dtype=float)
        self.avail = np.where(self.term > 0,
                              np.maximum(ael_power_from_dfig_pu(shaft, pp.losses), 0.0), 0.0)

    def p_avail(self, v):
        return np.interp(np.asarray(v, dtype=float), self.v, self.avail)

    def p_term(self, v):
        return np.interp(np.asarray(v, dtype=float), self.v, self.term)


def _tables(params: SystemParams) -> _Curves:

    return cached(params, "annual_curves", _Curves)


def turbine_power_w(params: SystemParams, v_hub_mps, parked=None) -> np.ndarray:
    """Steady DFIG terminal power (W) on the tracking curve at hub winds ``v_hub_mps`` (m/s):
    what the engine counts as ``e_wind``; 0 where ``parked`` (default: at or above the
    envelope's cut-out speed)."""
    v = np.asarray(v_hub_mps, dtype=float)
    out = _tables(params).p_term(v) * params.P_base
    off = v >= params.envelope.v_cut_out if parked is None else np.asarray(parked, dtype=bool)
    return np.where(off, 0.0, out)


def hourly_temperature_estimate(params: SystemParams, th: ThermalParams, v_hub, t_amb
                                ) -> np.ndarray:
    """Stack temperature (degC) at the start of each hour from a cheap serial pass.

    The stack is taken on at the steady available power
    (:class:`~swse_opt.scheduling.problem.AvailabilityTable`, capped at rated and at the warm-up
    limit) whenever that is at least the minimum load, else off; 10-min steps of the thermal
    balance with the heat of :meth:`StackModel.heat_W` tabulated over power and temperature,
    the temperature capped at ``T_set`` (the cooling controller holds it there) and an off
    stack relaxing to the ambient with the exact exponential of ``R_t C_t``.
    """

    tab = _tables(params)
    lim = limits_from_params(params, 1.0)
    sm = StackModel(params, th)
    p_grid = np.linspace(0.0, lim.p_rated_pu, 41)
    T_grid = np.linspace(0.0, max(th.T_set_C, 1.0), 19)
    q = np.array([[sm.heat_W(sm.current_A(pg * params.P_base, Tg), Tg) for pg in p_grid]
                  for Tg in T_grid])
    p_av = np.minimum(tab.p_avail(np.asarray(v_hub, dtype=float)), lim.p_max_pu)
    out = np.empty(len(p_av))
    T = float(t_amb[0])
    dt = 600.0
    decay = math.exp(-dt / (th.R_t_K_per_W * th.C_t_J_per_K))
    for h in range(len(p_av)):
        out[h] = T
        ta = float(t_amb[h])
        for _ in range(6):
            p = p_av[h] if p_av[h] >= lim.p_min_pu else 0.0
            p = min(p, th.load_limit_frac(T) * lim.p_rated_pu)
            if p <= 0.0:
                T = ta + (T - ta) * decay
                continue
            r = min(max(T, 0.0) / T_grid[-1], 1.0) * (T_grid.size - 1)
            i0 = min(int(r), T_grid.size - 2)
            w = r - i0
            qg = (1 - w) * np.interp(p, p_grid, q[i0]) + w * np.interp(p, p_grid, q[i0 + 1])
            T = min(T + (qg - (T - ta) / th.R_t_K_per_W) * dt / th.C_t_J_per_K,
                    max(T, th.T_set_C))
    return out


def parked_mask(v_mean_mps, v_cut_out: float, v_hyst: float, parked0: bool = False
                ) -> np.ndarray:
    """Seconds the turbine is parked: from the first second its hourly-mean wind
    ``v_mean_mps`` (m/s, one value per second) reaches ``v_cut_out`` until it falls below
    ``v_cut_out - v_hyst`` (m/s); ``parked0``: parked before the first second."""
    v_mean = np.ascontiguousarray(v_mean_mps, dtype=float)
    return hysteresis_mask(v_mean, float(v_cut_out), float(v_cut_out - v_hyst), bool(parked0))


def rotor_wind(cfg: AnnualConfig, t0: int, n: int, parked0: bool = False
               ) -> tuple[np.ndarray, np.ndarray]:
    """The engine's 1-s hub wind (m/s) of seconds ``t0 .. t0 + n - 1`` of the record
    (:func:`~.wind_year.turbulent_seconds` with the run's seed and turbulence) and the parked
    mask (:func:`parked_mask`: the cut-out on the hourly mean, with hysteresis, parked before
    ``t0`` when ``parked0``); a parked turbine sees no wind."""
    v = turbulent_seconds(np.asarray(cfg.v_hub_mps), t0, n, cfg.seed, cfg.turbulence,
                          cfg.hub_height_m)
    env = cfg.params.envelope
    v_mean = hourly_interp(np.asarray(cfg.v_hub_mps), np.arange(t0, t0 + n, dtype=float))
    return v, parked_mask(v_mean, env.v_cut_out, env.v_cut_out_hyst, parked0)


def run_chunk(cfg: AnnualConfig, first_hour: int, hours: int, detail: bool = False,
              on_hour=None, state=None) -> dict:
    """Simulate one chunk (``hours`` from ``first_hour``) after its warm-up.

    Parameters
    ----------
    cfg : AnnualConfig
        ``cfg.engine`` selects the Python loop or the compiled kernel (:mod:`.kernel`).
    first_hour, hours : int
    detail : bool
        Also return the 1-s trace.
    on_hour : callable, optional
        Called with the number of hours done (progress).
    state : numpy.ndarray, optional
        Compiled engine only: the plant state at ``first_hour``
        (:data:`~.kernel.STATE_FIELDS`, a previous chunk's ``state``); the chunk then starts
        from it, without warm-up.

    Returns
    -------
    dict
        ``hourly``: dict of arrays (one entry per hour, the columns of
        :func:`swse_opt.annual.aggregate.HOURLY_COLUMNS`), ``fatigue_pu`` (rainflow sum of the
        load), ``first_hour``, ``hours``, ``wall_s``; with ``detail`` also ``trace`` (1-s arrays
        of the chunk, warm-up excluded); the compiled engine also ``state`` (the plant state
        after the chunk).
    """

    if cfg.engine == "compiled":
        return _run_chunk_compiled(cfg, first_hour, hours, detail, on_hour, state)
    if state is not None:
        raise InputError("a chunk from a carried state needs engine 'compiled'")
    wall0 = time.perf_counter()
    p = cfg.params
    th = cfg.thermal if cfg.thermal is not None else thermal_params(p)
    sm = StackModel(p, th, cfg.degradation.du0_V)
    tab = _tables(p)
    sched = make_scheduler(cfg.scheduler, p, 1.0, **dict(cfg.scheduler_options))
    pp = sched.params
    lim = sched.limits
    r_step = lim.ramp_step_pu
    t_start = first_hour * 3600
    t0 = max(t_start - int(cfg.warmup_s), 0)
    n_warm = t_start - t0
    n = hours * 3600
    n_tot = n_warm + n
    n_fc = int(getattr(sched, "forecast_steps", sched.n_horizon))
    v_all, parked = rotor_wind(cfg, t0, n_tot + n_fc + 1)
    v_rotor = np.where(parked, 0.0, v_all)
    fc_of = forecaster(cfg.forecast, v_rotor, n_tot, n_fc)
    t_amb_h = np.asarray(cfg.t_amb_C, dtype=float)
    T = float(cfg.T0_C[t0 // 3600]) if cfg.T0_C else float(t_amb_h[t0 // 3600])

    eq = turbine_equilibrium(pp, float(v_rotor[0])) if v_rotor[0] > 0 else None
    omega0 = eq[0] if eq is not None else p.turbine.omega_B
    plant = SchedulingPlant(pp, 1.0, omega0, beta0_deg=initial_pitch(pp, omega0,
                                                                       float(v_rotor[0])))
    start = getattr(sched, "start_run", None)
    if start is not None:
        start(cfg.forecast)
    else:
        sched.reset()
    p_sb = p.electrolyzer.onoff.standby_frac * lim.p_rated_pu

    # 1-s records (after the warm-up)
    rec = {k: np.zeros(n) for k in ("v", "p", "pot", "term", "T", "u", "I", "h2", "shaft",
                                    "pitch", "standby", "cool", "omega", "beta", "v_rotor",
                                    "beta_ref")}
    on_r = np.zeros(n, dtype=bool)
    cause = np.full(n, -1, dtype=np.int8)
    short = np.zeros(n)
    full = np.zeros(n)
    ev_start = np.zeros(n, dtype=bool)
    ev_stop = np.zeros(n, dtype=bool)
    ev_trip = np.zeros(n, dtype=bool)
    ev_cold = np.zeros(n, dtype=bool)
    sb_state = np.zeros(n, dtype=bool)

    p_prev, on_prev, dwell, last_trip = 0.0, False, 10 ** 9, False
    heat = sm.heat_table(1.05 * lim.p_rated_pu * p.P_base)
    pot_all = tab.p_avail(v_all)
    term_all = tab.p_term(v_all)
    term_all[parked] = 0.0
    pot_all[parked] = 0.0
    code = {c: i for i, c in enumerate(CAUSES)}
    hour_steps = 0
    for k in range(n_tot):
        t = float(t0 + k)
        v = float(v_rotor[k])
        if parked[k]:
            p_cmd, on, beta, status = 0.0, False, 90.0, "parked"
        else:
            state = PlantState(t, plant.omega_pu, p_prev, on_prev, v, dwell,
                               stack_hot=T >= th.T_hot_C, beta_deg=plant.beta_deg)
            sp = sched.step(state, fc_of(k))
            p_cmd, on, beta, status = float(sp.p_ael_ref_pu), bool(sp.ael_on), \
                sp.beta_ref_deg, sp.status
        warm = False
        if on:
            cap = th.load_limit_frac(T) * lim.p_rated_pu
            if p_cmd > cap + 1e-12:
                p_cmd, warm = max(cap, lim.p_min_pu), True
        else:
            p_cmd = 0.0
        standby = False
        if not on and cfg.standby and T < th.T_set_C and not parked[k] and \
                float(available_at_speed_pu(pp, plant.omega_pu)) >= p_sb:
            standby = True
        smp = plant.step(p_sb if standby else p_cmd, on or standby, v, beta)
        q_sb = p_sb * p.P_base if standby else 0.0
        T_amb = float(t_amb_h[min(int(t // 3600), t_amb_h.size - 1)])
        q_gen = heat(p_cmd * p.P_base, T) if on else 0.0
        T_new, q_cool = thermal_step(th, T, q_gen, T_amb, 1.0, q_sb)
        started = on and not on_prev
        stopped = on_prev and not on
        tripped = stopped and (p_prev > lim.shutdown_pu + 1e-9 or status == "infeasible-safe")
        if stopped:
            last_trip = tripped
        j = k - n_warm
        if j >= 0:
            pot = float(pot_all[k])
            rec["v"][j], rec["p"][j], rec["pot"][j] = v_all[k], p_cmd, pot
            rec["term"][j], rec["T"][j] = term_all[k], T
            rec["shaft"][j], rec["pitch"][j] = smp.p_dfig_pu, smp.curtailed_pu_s
            rec["standby"][j] = float(dfig_power_for_ael_pu(p_sb, pp.losses)) if standby else 0.0
            rec["cool"][j], rec["omega"][j] = q_cool, smp.omega_pu
            rec["beta"][j], rec["v_rotor"][j], rec["beta_ref"][j] = smp.beta_deg, v, beta
            on_r[j], sb_state[j] = on, standby
            ev_start[j], ev_stop[j], ev_trip[j] = started, stopped, tripped
            ev_cold[j] = started and T < th.T_hot_C
            if not on:
                if parked[k]:
                    cause[j] = -1
                elif last_trip:
                    cause[j] = code["trips"]
                elif pot < lim.p_min_pu:
                    cause[j] = code["min_load"]
                else:
                    cause[j] = code["stopped"]
                short[j] = pot
            else:
                full[j] = max(pot - lim.p_max_pu, 0.0)
                short[j] = max(min(pot, lim.p_max_pu) - p_cmd, 0.0)
                if warm:
                    cause[j] = code["warmup"]
                elif p_cmd >= p_prev + r_step - 1e-9 and on_prev:
                    cause[j] = code["ramp"]
                else:
                    cause[j] = code["reserve"]
            hour_steps += 1
            if on_hour is not None and hour_steps == 3600:
                on_hour(1)
                hour_steps = 0
        T = T_new
        dwell = dwell + 1 if on == on_prev else 1
        p_prev, on_prev = (p_cmd if on else 0.0), on
    # the stack's current, voltage and hydrogen at each second's power and temperature, exact
    # (vectorised Newton); the loop's heat came from the bilinear table of the same model
    pw = np.where(on_r, rec["p"], 0.0) * p.P_base
    rec["I"] = np.where(on_r, sm.currents_A(pw, rec["T"]), 0.0)
    rec["u"] = np.where(on_r, sm.cell_voltage_V(rec["I"], rec["T"]), 0.0)
    rec["h2"] = np.where(on_r, sm.h2_kg_s(rec["I"], rec["T"]), 0.0)
    hourly = hourly_from_trace(rec, on_r, sb_state, cause, short, full, ev_start, ev_stop,
                               ev_trip, ev_cold, th, p.P_base)
    out = {"hourly": hourly, "fatigue_pu": rainflow_damage(rec["p"] / lim.p_rated_pu),
           "first_hour": first_hour, "hours": hours, "wall_s": time.perf_counter() - wall0}
    if detail:
        trace = {k: v.copy() for k, v in rec.items()}
        trace.update(on=on_r, standby_on=sb_state, cause=cause, start=ev_start, stop=ev_stop,
                     trip=ev_trip)
        trace["t_s"] = np.arange(t_start, t_start + n, dtype=float)
        out["trace"] = trace
    return out


def _fresh_state(cfg: AnnualConfig, pp, t0: int, v0: float) -> np.ndarray:
    """The independent chunk's initial state (:data:`~.kernel.STATE_FIELDS`): rotor at the
    MPPT equilibrium of the first wind sample ``v0`` (m/s), electrolyzer off and long off, the
    stack at the serial pass's temperature of hour ``t0 // 3600``."""
    p = cfg.params
    eq = turbine_equilibrium(pp, float(v0)) if v0 > 0 else None
    omega0 = eq[0] if eq is not None else p.turbine.omega_B
    t_amb_h = cfg.t_amb_C
    T = float(cfg.T0_C[t0 // 3600]) if cfg.T0_C else float(t_amb_h[t0 // 3600])
    return np.array([omega0, initial_pitch(pp, omega0, float(v0)), 0.0, 0.0, 10.0 ** 9, 0.0,
                     T, 0.0, 0.0])


def _run_chunk_compiled(cfg: AnnualConfig, first_hour: int, hours: int, detail: bool,
                        on_hour, state) -> dict:
    """:func:`run_chunk` with the compiled kernel (:func:`.kernel.simulate_seconds`)."""
    wall0 = time.perf_counter()
    p = cfg.params
    compiled_support(p, cfg.scheduler, cfg.forecast, dict(cfg.scheduler_options))
    th = cfg.thermal if cfg.thermal is not None else thermal_params(p)
    sm = StackModel(p, th, cfg.degradation.du0_V)
    tab = _tables(p)
    sched = make_scheduler(cfg.scheduler, p, 1.0, **dict(cfg.scheduler_options))
    sched.start_run(cfg.forecast)
    k, tb = kernel_consts(p, sched, th, sm, cfg.standby)
    t_start = first_hour * 3600
    t0 = max(t_start - int(cfg.warmup_s), 0) if state is None else t_start
    n_warm = t_start - t0
    n = hours * 3600
    n_tot = n_warm + n
    parked0 = state is not None and bool(state[7] > 0.5)
    v_all, parked = rotor_wind(cfg, t0, n_tot + k.n_ahead + 1, parked0)
    v_rotor = np.where(parked, 0.0, v_all)
    pot_all = np.where(parked, 0.0, tab.p_avail(v_all))
    term_all = np.where(parked, 0.0, tab.p_term(v_all))
    st = _fresh_state(cfg, sched.params, t0, float(v_rotor[0])) if state is None \
        else np.array(state, dtype=float)
    pav = wind_tables(p, v_rotor)
    priced = k.price_hot > 0.0 or k.price_cold > 0.0
    res = simulate_seconds(k, tb, v_all, parked, pot_all, term_all, pav,
                           stint_avail(p, v_rotor) if priced or k.start_timing else pav,
                           np.asarray(cfg.t_amb_C, dtype=float), t0, n_warm, n, st, detail)
    st[7] = float(parked[n_tot - 1])
    hourly = hourly_from_sums({c: res["sums"][:, i] for i, c in enumerate(SUM_COLUMNS)},
                              p.P_base)
    if on_hour is not None:
        on_hour(hours)
    out = {"hourly": hourly, "fatigue_pu": float(rainflow_sum(res["reversals"])),
           "first_hour": first_hour, "hours": hours, "state": st,
           "wall_s": time.perf_counter() - wall0}
    if detail:
        trace = {c: res["rec"][:, i].copy() for i, c in enumerate(DETAIL_FLOAT)}
        fl = {c: res["flags"][:, i].copy() for i, c in enumerate(DETAIL_FLAGS)}
        trace.update(on=fl["on"], standby_on=fl["standby_on"], cause=res["cause"],
                     start=fl["start"], stop=fl["stop"], trip=fl["trip"])
        trace["t_s"] = np.arange(t_start, t_start + n, dtype=float)
        out["trace"] = trace
    return out


# ---------------------------------------------------------------------------------- driver


def _chunk_path(folder: Path, c: int) -> Path:
    return folder / f"chunk_{c:05d}.npz"


def _save_chunk(folder: Path, c: int, res: dict) -> None:
    tmp = folder / f".chunk_{c:05d}.{os.getpid()}.tmp.npz"
    arrays = {f"h_{k}": np.asarray(v) for k, v in res["hourly"].items()}
    extra = {"state": res["state"]} if "state" in res else {}
    np.savez(tmp, **arrays, fatigue_pu=res["fatigue_pu"], first_hour=res["first_hour"],
             hours=res["hours"], wall_s=res["wall_s"], **extra)
    os.replace(tmp, _chunk_path(folder, c))       # atomic: a chunk file is whole or absent


def _load_chunk(path: Path) -> dict:
    with np.load(path) as z:
        out = {"hourly": {k[2:]: z[k] for k in z.files if k.startswith("h_")},
               "fatigue_pu": float(z["fatigue_pu"]), "first_hour": int(z["first_hour"]),
               "hours": int(z["hours"]), "wall_s": float(z["wall_s"])}
        if "state" in z.files:
            out["state"] = np.array(z["state"])
        return out


def _worker(args):
    cfg, c, h0, nh, folder = args
    res = run_chunk(cfg, h0, nh)
    if folder is not None:
        _save_chunk(Path(folder), c, res)
    return c, res


def _carried(cfg: AnnualConfig, done: dict, c: int):
    """The state chunk ``c`` starts from: the previous chunk's end state with
    ``carry_state``, else None (its own warm-up)."""
    if not cfg.carry_state or c == 0:
        return None
    prev = done.get(c - 1)
    if prev is None or "state" not in prev:
        raise InputError(f"carry_state: chunk {c - 1} (or its end state) is missing")
    return prev["state"]


def annual_config(params="paper-1p5mw", wind_year=None, scheduler="greedy", days=None,
                  hours=None, chunk_hours=24, warmup_s=3600, seed=0, turbulence="A",
                  hub_height_m=DEFAULT_HUB_HEIGHT_M, height_law="log", z0_m=None,
                  standby=False, degradation=None, thermal=None, forecast="perfect",
                  start_hour=0, engine="auto", carry_state=False, scheduler_options=None):
    """The checked :class:`AnnualConfig` of :func:`run_annual`'s arguments, the wind year, the
    first hour and the number of hours (``engine="auto"``: the compiled kernel where it
    implements the run, :func:`~.kernel.compiled_support`, else the Python loop)."""
    from .wind_year import load_wind_year

    p = params if isinstance(params, SystemParams) else load_params(params)
    wy = wind_year if isinstance(wind_year, WindYear) else load_wind_year(wind_year)
    n_total = wy.n_hours
    if days is not None and hours is not None:
        raise InputError("give days or hours, not both")
    if days is not None:
        if not (float(days) > 0):
            raise InputError(f"days = {days!r} must be > 0")
        n_h = int(round(float(days) * 24))
    elif hours is not None:
        n_h = int(hours)
    else:
        n_h = n_total
    start_hour = int(start_hour)
    if not (0 <= start_hour < n_total and 1 <= n_h <= n_total - start_hour):
        raise InputError(f"the run must cover 1 to {n_total - start_hour} hours of {wy.name!r} "
                         f"from hour {start_hour} (of 0 .. {n_total - 1}), got {n_h}")
    if int(chunk_hours) < 1 or int(warmup_s) < 0:
        raise InputError(f"chunk_hours = {chunk_hours!r} must be >= 1 and warmup_s = "
                         f"{warmup_s!r} >= 0")

    if scheduler not in METHODS:
        raise InputError(f"scheduler {scheduler!r} unknown; allowed: {', '.join(METHODS)}")
    opts = dict(scheduler_options or {})
    if opts:
        try:
            make_scheduler(scheduler, p, 1.0, **opts)
        except SchedulerError as exc:
            raise InputError(f"scheduler option: {exc}") from None
    engine = _engine_of(p, engine, scheduler, forecast, opts)
    if carry_state and engine != "compiled":
        raise InputError("carry_state needs engine 'compiled' (the Python engine runs "
                         "independent chunks)")
    th = thermal_params(p, **(thermal or {}))
    deg = degradation or DegradationParams()
    v_hub = wy.hub_speed(hub_height_m, height_law, z0_m)
    t_amb = wy.ambient_C()
    T0 = hourly_temperature_estimate(p, th, v_hub, t_amb)
    cfg = AnnualConfig(p, scheduler, tuple(float(x) for x in v_hub),
                       tuple(float(x) for x in t_amb), n_h, int(chunk_hours), int(warmup_s),
                       int(seed), turbulence, float(hub_height_m), bool(standby), th, deg,
                       forecast, tuple(float(x) for x in T0), engine, bool(carry_state),
                       tuple(sorted(opts.items())))
    return cfg, wy, start_hour, n_h


ENGINES = ("auto", "compiled", "python")
"""Values of the ``engine`` option."""


def _engine_of(p: SystemParams, engine: str, scheduler: str, forecast: str,
               options: dict | None = None) -> str:
    """The engine a run uses: ``engine`` checked, ``auto`` resolved."""
    if engine not in ENGINES:
        raise InputError(f"engine {engine!r} unknown; allowed: {', '.join(ENGINES)}")
    if engine == "compiled":
        compiled_support(p, scheduler, forecast, options)
        return engine
    if engine == "auto":
        try:
            compiled_support(p, scheduler, forecast, options)
        except InputError:
            return "python"
        return "compiled"
    return engine


def run_annual(params="paper-1p5mw", wind_year: WindYear | str | None = None,
               scheduler: str = "greedy", days: float | None = None, hours: int | None = None,
               jobs: int = 1, executor: str = "process", chunk_hours: int = 24,
               warmup_s: int = 3600, seed: int = 0, turbulence="A",
               hub_height_m: float = DEFAULT_HUB_HEIGHT_M, height_law: str = "log",
               z0_m: float | None = None, standby: bool = False,
               degradation: DegradationParams | None = None, thermal: dict | None = None,
               forecast: str = "perfect", chunk_dir=None, resume: bool = False,
               progress: bool = False, detail_day: int | None = None, start_hour: int = 0,
               engine: str = "auto", carry_state: bool = False,
               scheduler_options: dict | None = None):
    """Simulate a wind year (or its first days/hours); see the module docstring.

    Parameters
    ----------
    params : str or SystemParams
    wind_year : WindYear, path or None
        None: pvlib's Sand Point TMY3 (:func:`~.wind_year.default_wind_year_path`).
    scheduler : str
    days, hours : float, int, optional
        Length: the first ``days`` days or ``hours`` hours (default the whole record).
    jobs : int
        Worker processes (1: serial, in this process).
    executor : {"process", "dask"}
        ``concurrent.futures`` processes or ``dask`` (its process scheduler).
    chunk_hours, warmup_s : int
        Chunk length (h) and warm-up before each chunk (s).
    seed, turbulence, hub_height_m, height_law, z0_m
        Wind (:mod:`.wind_year`).
    standby : bool
        Hot standby instead of a cooling stop.
    degradation : DegradationParams, optional
    thermal : dict, optional
        Overrides of :func:`~.thermal.thermal_params` fields.
    forecast : str
    chunk_dir : path, optional
        Folder for the finished chunks (one ``.npz`` each, written atomically); with
        ``resume`` the chunks already there (of the same run) are kept.
    progress : bool
        Bar over the simulated hours (the first hour excluded from the rate: :class:`StepProgress`).
    detail_day : int, optional
        Also return the 1-s trace of this day (0-based, counted from ``start_hour``; the day's
        seconds within the run), re-simulated on its own chunk.
    start_hour : int
        First hour of the record to simulate (default 0).
    engine : {"auto", "compiled", "python"}
        The per-second loop: ``compiled`` (:mod:`.kernel`, greedy with a perfect forecast and
        the analytic Cp), ``python`` (the scheduler objects, any scheduler), ``auto`` (compiled
        where it implements the run).
    carry_state : bool
        Serial runs with the compiled engine: each chunk starts from the previous one's end
        state (exact across the boundaries) instead of its own warm-up.
    scheduler_options : dict, optional
        Options of the scheduler (:meth:`~swse_opt.scheduling.scheduler.Scheduler.
        default_options`), e.g. the start price ``start_cost_kg`` / ``cold_start_cost_kg``.

    Returns
    -------
    AnnualResult
    """

    cfg, wy, start_hour, n_h = annual_config(
        params, wind_year, scheduler, days, hours, chunk_hours, warmup_s, seed, turbulence,
        hub_height_m, height_law, z0_m, standby, degradation, thermal, forecast, start_hour,
        engine, carry_state, scheduler_options)
    if executor not in ("process", "dask"):
        raise InputError(f"executor {executor!r} unknown; allowed: process, dask")
    if int(jobs) < 1:
        raise InputError(f"jobs = {jobs!r} must be >= 1")
    if carry_state and int(jobs) > 1:
        raise InputError(f"carry_state runs the chunks in sequence: jobs = {jobs!r} must be 1 "
                         "(independent chunks run in parallel)")
    p = cfg.params
    plan = chunk_plan(n_h, int(chunk_hours), start_hour)
    folder = None if chunk_dir is None else Path(chunk_dir)
    done: dict[int, dict] = {}
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        ident = folder / "run.json"
        meta = {"identity": f"{cfg.identity()}-h{start_hour}", "chunks": len(plan), "wind": wy.source,
                "params": p.name, "scheduler": scheduler, "start_hour": start_hour}
        if resume and ident.is_file():
            old = json.loads(ident.read_text())
            if old.get("identity") != meta["identity"]:
                raise InputError(f"{folder}: holds chunks of a different run (identity "
                                 f"{old.get('identity')} != {meta['identity']}); use another "
                                 "--out or delete the folder")
            for c in range(len(plan)):
                if _chunk_path(folder, c).is_file():
                    done[c] = _load_chunk(_chunk_path(folder, c))
        else:
            for f in folder.glob("chunk_*.npz"):
                f.unlink()
        ident.write_text(json.dumps(meta, indent=1))
    todo = [c for c in range(len(plan)) if c not in done]
    want = set()
    if detail_day is not None:
        d = int(detail_day)
        if not 0 <= d < math.ceil(n_h / 24):
            raise InputError(f"detail day {detail_day!r} is outside the run (0 .. "
                             f"{math.ceil(n_h / 24) - 1})")
        lo_h, hi_h = start_hour + 24 * d, min(start_hour + 24 * (d + 1), start_hour + n_h)
        want = {c for c, (h0, nh) in enumerate(plan) if h0 < hi_h and h0 + nh > lo_h}
    traces: dict[int, dict] = {}
    wall0 = time.perf_counter()
    with StepProgress(n_h, f"annual {scheduler}", progress, unit="h") as bar:
        bar.advance(sum(done[c]["hours"] for c in done)) if done else None
        if int(jobs) == 1 or len(todo) <= 1:
            for c in todo:
                h0, nh = plan[c]
                res = run_chunk(cfg, h0, nh, detail=c in want, on_hour=bar.advance,
                                state=_carried(cfg, done, c))
                if "trace" in res:
                    traces[c] = res.pop("trace")
                if folder is not None:
                    _save_chunk(folder, c, res)
                done[c] = res
        else:
            args = [(cfg, c, plan[c][0], plan[c][1], None if folder is None else str(folder))
                    for c in todo]
            if executor == "dask":
                try:
                    import dask
                except ImportError:
                    raise InputError("--executor dask needs dask: pip install "
                                     "'swse_opt[dask]'") from None

                tasks = [dask.delayed(_worker)(a) for a in args]
                for c, res in dask.compute(*tasks, scheduler="processes",
                                           num_workers=int(jobs)):
                    done[c] = res
                    bar.advance(res["hours"])
            else:
                import multiprocessing as mp
                from concurrent.futures import ProcessPoolExecutor, as_completed

                ctx = mp.get_context("spawn")
                with ProcessPoolExecutor(int(jobs), mp_context=ctx) as ex:
                    futs = [ex.submit(_worker, a) for a in args]
                    for f in as_completed(futs):
                        c, res = f.result()
                        done[c] = res
                        bar.advance(res["hours"])
    detail = None
    if want:      # chunks run in this process kept their trace; the others are re-simulated
        parts = []
        for c in sorted(want):
            h0, nh = plan[c]
            tr = traces[c] if c in traces else run_chunk(
                cfg, h0, nh, detail=True, state=_carried(cfg, done, c))["trace"]
            a, b = (max(lo_h, h0) - h0) * 3600, (min(hi_h, h0 + nh) - h0) * 3600
            parts.append({k: np.asarray(v)[a:b] for k, v in tr.items()})
        detail = {k: np.concatenate([q[k] for q in parts]) for k in parts[0]}
    chunks = [done[c] for c in range(len(plan))]
    return AnnualResult.from_chunks(cfg, wy, combine(cfg, wy, chunks, start_hour),
                                    chunks, time.perf_counter() - wall0, detail)
