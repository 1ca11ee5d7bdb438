"""The run loop: a scheduler's setpoints applied to the scheduling plant, step by step."""

from __future__ import annotations

import math

import numpy as np

from ..components.chain_losses import dfig_power_for_ael_pu
from ..errors import SchedulerError
from ..progress import StepProgress
from ..safe_io import check_interrupt, interrupt_guard
from ..steady.operating_point import turbine_equilibrium
from .availability import available_at_speed_pu
from .bound import clairvoyant_bound
from .forecast import forecaster, perfect_forecast
from .hydrogen_map import h2_rate_kg_s_of_pu
from .plant import SchedulingPlant, initial_pitch
from .result import ScheduleResult
from .types import PlantState

__all__ = ["rollout", "wind_samples"]


def wind_samples(wind, dt: float, t_end, n_extra: int):
    """True wind at ``t_k = t0 + k dt`` (``k < T + n_extra``, end value held), ``(t0, T, v)``.

    ``wind``: a WindSeries or a 1-D array sampled at ``dt`` from t = 0 (m/s); ``T`` steps up to
    ``t_end`` (s, default the end of the series).
    """
    if t_end is not None and not float(t_end) > 0:   # also refuses NaN
        raise SchedulerError(f"t_end must be a positive number of seconds, got {t_end!r}")
    if hasattr(wind, "t_s") and hasattr(wind, "at"):
        t0 = float(wind.t_s[0])
        span = (float(wind.t_s[-1]) if t_end is None else float(t_end)) - t0
        n = int(math.floor(span / dt + 1e-9))
        v = np.asarray(wind.at(t0 + dt * np.arange(n + n_extra)), dtype=float)
    else:
        arr = np.asarray(wind, dtype=float)
        if arr.ndim != 1 or arr.size < 1:
            raise SchedulerError(f"wind must be a WindSeries or a 1-D array, got shape {arr.shape}")
        if (bad := np.flatnonzero(~np.isfinite(arr) | (arr < 0))).size:
            raise SchedulerError(f"wind entry {int(bad[0])} is {float(arr[bad[0]])!r}: speeds must be "
                                 "finite and >= 0 m/s")
        t0 = 0.0
        n = arr.size if t_end is None else int(math.floor(float(t_end) / dt + 1e-9))
        v = perfect_forecast(arr, 0, n + n_extra)
    if n < 1:
        raise SchedulerError(f"the wind series is shorter than one step of {dt} s")
    return t0, n, v


def rollout(sched, wind, forecast="perfect", t_end=None, omega0=None, progress=False,
            bound=True, ael_on0=False, offline=None):
    """Step the scheduling plant forward with ``sched``'s setpoints (:meth:`Scheduler.run`).

    Parameters
    ----------
    sched : Scheduler
        Anything with ``params``, ``dt_s``, ``n_horizon``, ``limits``, ``name``, ``reset()`` and
        ``step(state, forecast) -> Setpoint``.
    wind, forecast, t_end, omega0, progress, bound, ael_on0, offline
        As in :meth:`swse_opt.scheduling.scheduler.Scheduler.run`.

    Returns
    -------
    ScheduleResult
        After Ctrl-C (``KeyboardInterrupt``) the steps done so far, ``complete=False`` (no bound
        or offline optimum is computed then).
    """
    p, dt, n_h = sched.params, sched.dt_s, sched.n_horizon
    n_fc = int(getattr(sched, "forecast_steps", n_h))
    t0, n, v = wind_samples(wind, dt, t_end, n_fc + 1)
    fc_of = forecaster(forecast, v, n, n_fc)
    if omega0 is None:
        eq = turbine_equilibrium(p, float(v[0])) if v[0] > 0 else None
        omega0 = eq[0] if eq is not None else p.turbine.omega_B
    omega0 = float(omega0)
    p_prev = 0.0
    if ael_on0:
        p_prev = float(min(max(available_at_speed_pu(p, omega0), sched.limits.p_min_pu),
                           sched.limits.p_max_pu))
    on_prev = bool(ael_on0)
    p0, on0 = p_prev, on_prev
    d0 = float(dfig_power_for_ael_pu(p_prev, p.losses)) if on_prev else 0.0
    plant = SchedulingPlant(p, dt, omega0, beta0_deg=initial_pitch(p, omega0, float(v[0]), d0))
    start = getattr(sched, "start_run", None)
    if start is not None:
        start(forecast)
    else:
        sched.reset()
    dwell = 10 ** 9
    cols = {k: [] for k in ("t_s", "v_wind_mps", "p_ael_pu", "p_dfig_pu", "omega_pu",
                            "omega_end_pu", "beta_deg", "ael_on", "curtailed_pu_s",
                            "pitch_rate_ok", "status", "message", "solve_time_s", "mode")}
    complete = True
    k_done = 0
    with StepProgress(n, sched.name, progress) as bar, interrupt_guard():
        try:
            for k in range(n):
                _advance(sched, plant, fc_of, cols, t0 + k * dt, float(v[k]), k, p_prev,
                         on_prev, dwell)
                check_interrupt()   # a step solved under a (swallowed) Ctrl-C is not kept
                k_done = k + 1
                dwell = dwell + 1 if bool(cols["ael_on"][-1]) == bool(on_prev) else 1
                p_prev, on_prev = cols["p_ael_pu"][-1], cols["ael_on"][-1]
                bar.advance()
        except KeyboardInterrupt:   # keep the steps done; the result says it is incomplete
            complete = False
            cols = {key: c[:k_done] for key, c in cols.items()}
    n = len(cols["t_s"])

    pa = np.asarray(cols["p_ael_pu"], dtype=float)
    on = np.asarray(cols["ael_on"], dtype=bool)
    rate = np.where(on, h2_rate_kg_s_of_pu(p, np.where(on, pa, 0.0)), 0.0)
    cols["h2_kg"] = np.cumsum(rate * dt)
    res_bound = None
    if bound and complete:
        res_bound = clairvoyant_bound(p, v[:n], dt, omega0_pu=omega0, p0_pu=p0, on0=on0,
                                      limits=sched.limits)
    res_off = offline if (offline is not None and not isinstance(offline, bool)) else None
    if offline is True and complete:
        from .offline import offline_optimum

        res_off = offline_optimum(p, v[:n], dt, limits=sched.limits, omega0_pu=omega0, p0_pu=p0,
                                  on0=on0, onoff=getattr(sched, "onoff", None), bound=False)
    return ScheduleResult(sched.name, p, dt, cols, sched.limits, p0, on0, res_bound, res_off,
                          complete=complete)


def _advance(sched, plant, fc_of, cols, t, v, k, p_prev, on_prev, dwell=10 ** 9) -> None:
    """One scheduler decision applied to the plant, appended to ``cols``; ``dwell``: steps
    in the present on/off state."""
    state = PlantState(t, plant.omega_pu, p_prev, on_prev, v, dwell, beta_deg=plant.beta_deg)
    sp = sched.step(state, fc_of(k))
    w_start = plant.omega_pu
    smp = plant.step(sp.p_ael_ref_pu, sp.ael_on, v, sp.beta_ref_deg)
    for key, val in (("t_s", t), ("v_wind_mps", v), ("p_ael_pu", sp.p_ael_ref_pu),
                     ("p_dfig_pu", smp.p_dfig_pu), ("omega_pu", w_start),
                     ("omega_end_pu", smp.omega_pu), ("beta_deg", smp.beta_deg),
                     ("ael_on", sp.ael_on), ("curtailed_pu_s", smp.curtailed_pu_s),
                     ("pitch_rate_ok", smp.pitch_rate_ok), ("status", sp.status),
                     ("message", sp.message), ("solve_time_s", sp.solve_time_s),
                     ("mode", sp.mode)):
        cols[key].append(val)
