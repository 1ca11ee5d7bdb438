"""The battery-formed plant over a period of a wind year, on the storage-less engine's inputs.

:func:`run_bess_year` takes the same inputs as :func:`swse_opt.annual.run_annual` and feeds the
battery-formed plant (:func:`~swse_opt.bess.plant.simulate_bess_plant`) with

* the **same 1-s wind** (:func:`swse_opt.annual.engine.rotor_wind`: the engine's turbulent
  seconds with the same seed, turbulence and hub height, and the same parking above the
  cut-out), turned into the turbine's MPPT terminal power by the engine's
  :func:`~swse_opt.annual.engine.turbine_power_w` (so ``e_wind_kwh`` is identical);
* the **same electrical chain**: the AC-bus power ``p`` gives the stack
  ``s - chain_loss(s)`` with ``s`` the DFIG's shaft-side power for ``p``
  (:func:`~swse_opt.scheduling.plant.shaft_power_pu`,
  :func:`~swse_opt.components.chain_losses.chain_loss_pu`), the map by which the engine's
  availability ``e_avail_kwh`` is computed (:func:`chain_table`);
* the set's **restart times** (``[electrolyzer.onoff]``) with the hot window the time a
  stopped stack takes to cool from ``T_set`` to ``T_hot`` by the engine's thermal model at the
  period's mean ambient (:func:`hot_window_s`: the cooling controller's band, then
  ``R_t C_t ln((T_band - T_amb) / (T_hot - T_amb))``).

The resulting stack-power trace then goes through the storage-less plant's stack physics:
the lumped thermal model second by second (:func:`~swse_opt.annual.thermal.thermal_step` with
the heat of :meth:`~swse_opt.annual.thermal.StackModel.heat_table`), the warm-up load limit
of a cold stack applied by clipping (the clipped power is counted as curtailment ``warmup``;
the battery dispatch is not re-run for it), the current, voltage and hydrogen at each second's
temperature (:class:`~swse_opt.annual.thermal.StackModel`), the hourly aggregates of
:func:`~swse_opt.annual.aggregate.hourly_from_trace` and the stack degradation and its
replacements of :func:`~swse_opt.annual.aggregate.combine`. The battery's wear is
:func:`~swse_opt.bess.degradation.battery_life` of the SOC trace.

Hourly columns (:data:`swse_opt.annual.aggregate.HOURLY_COLUMNS` plus :data:`BESS_COLUMNS`):
as the engine's, with for this plant ``e_shaft_kwh`` the chain input at the AC bus,
``e_pitch_kwh`` the wind the battery could not take (pitched away), ``e_standby_kwh`` zero,
``curt_<cause>_kwh`` zero except ``warmup`` (the causes of the battery plant are
``curt_bess_full_kwh`` and ``curt_bess_power_kwh``, AC side), and ``e_rotor_kwh`` the rest of
``e_avail - e_ael - curt``: here the battery's net storage and its losses on the stack side.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple

import numpy as np

from ..annual.aggregate import CAUSES, AnnualResult, _per_hour, combine, hourly_from_trace
from ..annual.degradation import rainflow_damage
from ..annual.engine import annual_config, rotor_wind, turbine_power_w
from ..annual.kernel import _heat, _load_limit
from ..annual.thermal import StackModel, thermal_step
from ..annual.wind_year import DEFAULT_HUB_HEIGHT_M
from ..components.chain_losses import chain_loss_pu
from ..errors import InputError
from ..scheduling.limits import limits_from_params
from ..scheduling.plant import planning_params, shaft_power_pu
from .degradation import BatteryAging, battery_life
from .plant import BessSpec, njit, simulate_bess_plant

__all__ = ["BESS_COLUMNS", "chain_table", "hot_window_s", "run_bess_year", "bess_spec_hours"]

#: Hourly columns of the battery plant in addition to the engine's.
BESS_COLUMNS = ("soc_mean", "e_batt_in_kwh", "e_batt_out_kwh", "e_batt_loss_kwh",
                "curt_bess_full_kwh", "curt_bess_power_kwh", "e_shed_kwh")


def chain_table(params, n: int = 241) -> tuple[np.ndarray, np.ndarray]:
    """The electrolyzer chain as the monotone table :func:`simulate_bess_plant` needs.

    Parameters
    ----------
    params : SystemParams
    n : int
        Grid points.

    Returns
    -------
    ac_w, stack_w : ndarray
        AC-bus power (W, 0 to 1.5 x the base) and the stack power it gives (W): the
        shaft-side power of the DFIG for that terminal power less the set's chain loss, the
        engine's availability map (negative below the chain's no-load loss, so the table
        stays strictly increasing).
    """

    pp = planning_params(params)
    ac = np.linspace(0.0, 1.5, int(n))
    shaft = np.asarray(shaft_power_pu(pp, ac), dtype=float)
    st = shaft - np.asarray(chain_loss_pu(shaft, pp.losses), dtype=float)
    if np.any(np.diff(st) <= 0):
        raise InputError(f"{params.name}: the chain loss model is not monotone between 0 and "
                         "1.5 pu; the battery plant needs an increasing AC -> stack map")
    return ac * params.P_base, st * params.P_base


#: The thermal scalars of :func:`_stack_loop` (the fields of the compiled kernel's
#: :data:`~swse_opt.annual.kernel.KernelConsts` that its ``_heat`` and ``_load_limit`` read).
_StackK = namedtuple("_StackK", ["heat_p0", "heat_dp", "heat_T0", "heat_dT", "T_set", "T_cold",
                                 "load_frac_cold", "band", "Q_cool_max", "T_cw", "R_t", "C_t"])


@njit(cache=True, nogil=True)
def _stack_loop(k, heat_q, p_stack, on, t_amb_h, T0, p_rated_w):
    """The stack's temperature second by second under the battery plant's stack power
    (compiled): the warm-up load limit clips the power of a cold stack (the clipped part
    returned as ``warm_cut``, W), the heat of the clipped power at the second's temperature
    (:class:`~swse_opt.annual.thermal.HeatTable`) and the explicit thermal step of
    :func:`~swse_opt.annual.thermal.thermal_step` (1 s). Returns ``(p_st, T, warm_cut)``:
    stack power (W), temperature at the start of each second (degC), clipped power (W)."""
    n = p_stack.shape[0]
    p_st = np.empty(n)
    T_tr = np.empty(n)
    warm_cut = np.zeros(n)
    T = T0
    for kk in range(n):
        T_tr[kk] = T
        pk = p_stack[kk]
        q_gen = 0.0
        if on[kk]:
            cap = _load_limit(k, T) * p_rated_w
            if pk > cap:
                warm_cut[kk] = pk - cap
                pk = cap
            q_gen = _heat(k, heat_q, pk, T)
        p_st[kk] = pk
        u = min(max((T - k.T_set + k.band) / k.band, 0.0), 1.0)
        q_cool = u * k.Q_cool_max * max(T - k.T_cw, 0.0) / max(k.T_set - k.T_cw, 1e-9)
        q_loss = (T - t_amb_h[kk // 3600]) / k.R_t
        T = T + (q_gen - q_loss - q_cool) * 1.0 / k.C_t
    return p_st, T_tr, warm_cut


def hot_window_s(th, T_amb_C: float) -> float:
    """Time (s) a stopped stack takes to cool from ``T_set`` to ``T_hot`` by the engine's
    lumped thermal model at ambient ``T_amb_C`` (degC).

    The cooling controller still runs in its proportional band below ``T_set``: that part is
    stepped with :func:`~swse_opt.annual.thermal.thermal_step` (1-s steps); below the band the
    stack relaxes to the ambient, ``R_t C_t ln((T_band - T_amb) / (T_hot - T_amb))``. ``inf``
    when the ambient is at or above ``T_hot`` (the stack never gets cold).
    """
    if T_amb_C >= th.T_hot_C:
        return math.inf
    T, t = th.T_set_C, 0.0
    t_band = th.T_set_C - th.band_K
    while T > max(t_band, th.T_hot_C):
        T, _ = thermal_step(th, T, 0.0, T_amb_C, 1.0)
        t += 1.0
    if T <= th.T_hot_C:
        return t
    return t + th.R_t_K_per_W * th.C_t_J_per_K * math.log((T - T_amb_C) / (th.T_hot_C - T_amb_C))


def bess_spec_hours(params, hours: float, **kw) -> BessSpec:
    """A battery with the electrolyzer's rated power and ``hours`` of it as nameplate energy
    (kW, kWh), other :class:`BessSpec` fields from ``kw``."""
    p_kw = params.electrolyzer.P_rated / 1e3
    return BessSpec(p_kw, float(hours) * p_kw, **kw)


def run_bess_year(params="paper-1p5mw", wind_year=None, spec: BessSpec | None = None,
                  days: float | None = None, hours: int | None = None, start_hour: int = 0,
                  seed: int = 0, turbulence="A", hub_height_m: float | None = None,
                  height_law: str = "log", z0_m: float | None = None, degradation=None,
                  thermal: dict | None = None, aging: BatteryAging | None = None,
                  soc0: float | None = None, detail: bool = False) -> AnnualResult:
    """Simulate the battery-formed plant over a period of a wind year (module docstring).

    Parameters
    ----------
    params : str or SystemParams
    wind_year : WindYear, path or None
        As :func:`swse_opt.annual.run_annual` (None: pvlib's Sand Point TMY3).
    spec : BessSpec
        The battery (required).
    days, hours, start_hour : optional
        The period, as :func:`~swse_opt.annual.run_annual`.
    seed, turbulence, hub_height_m, height_law, z0_m
        The wind, as the engine's.
    degradation : DegradationParams, optional
        Stack degradation (the engine's default).
    thermal : dict, optional
        Overrides of :func:`~swse_opt.annual.thermal.thermal_params`.
    aging : BatteryAging, optional
        Battery aging model (Xu et al. 2018 defaults).
    soc0 : float, optional
        Initial SOC (-), default mid-window.
    detail : bool
        Keep the 1-s trace in ``.detail``.

    Returns
    -------
    AnnualResult
        ``hourly`` with the engine's columns and :data:`BESS_COLUMNS`; ``summary`` with the
        engine's keys (``scheduler`` is ``"bess"``, ``curtailment_kwh`` holds ``warmup``,
        ``bess_full``, ``bess_power``) and ``bess_kw``, ``bess_kwh``, ``rte``,
        ``soc_mean``, ``e_batt_in_kwh``, ``e_batt_out_kwh``, ``e_batt_loss_kwh``,
        ``e_stored_delta_kwh``, ``e_load_kwh`` (chain input at the AC bus),
        ``e_shed_kwh``, ``battery_life_years``, ``battery_equivalent_full_cycles``,
        ``hot_window_s``.
    """

    if not isinstance(spec, BessSpec):
        raise InputError("run_bess_year needs a BessSpec (battery power and energy)")
    wall0 = time.perf_counter()
    hub = DEFAULT_HUB_HEIGHT_M if hub_height_m is None else float(hub_height_m)
    cfg, wy, h0, n_h = annual_config(params, wind_year, "greedy", days, hours, 24, 0, seed,
                                     turbulence, hub, height_law, z0_m, False, degradation,
                                     thermal, "perfect", start_hour)
    p = cfg.params
    th = cfg.thermal
    e = p.electrolyzer
    lim = limits_from_params(p, 1.0)
    P = p.P_base
    t0, n = h0 * 3600, n_h * 3600
    v, parked = rotor_wind(cfg, t0, n)
    p_wind = turbine_power_w(p, v, parked)
    ac_w, st_w = chain_table(p)
    t_amb_h = np.asarray(cfg.t_amb_C, dtype=float)[h0:h0 + n_h]
    hot = hot_window_s(th, float(t_amb_h.mean()))
    tr = simulate_bess_plant(
        p_wind, spec, p_rated_w=lim.p_rated_pu * P, p_min_w=lim.p_min_pu * P,
        ramp_w_per_s=lim.ramp_step_pu * P, min_on_s=e.onoff.min_on_s,
        min_off_s=e.onoff.min_off_s, restart_hot_s=e.onoff.restart_hot_s,
        restart_cold_s=e.onoff.restart_cold_s, hot_window_s=min(hot, 1e12),
        chain_ac_w=ac_w, chain_stack_w=st_w, soc0=soc0)

    # the stack: temperature second by second, warm-up clip, then U-I and Faraday
    sm = StackModel(p, th, cfg.degradation.du0_V)
    heat = sm.heat_table(1.05 * lim.p_rated_pu * P)
    T = float(cfg.T0_C[h0]) if cfg.T0_C else float(t_amb_h[0])
    on = tr.on
    sk = _StackK(heat_p0=heat.p0, heat_dp=heat.dp, heat_T0=heat.T0, heat_dT=heat.dT,
                 T_set=th.T_set_C, T_cold=th.T_cold_C, load_frac_cold=th.load_frac_cold,
                 band=th.band_K, Q_cool_max=th.Q_cool_max_W, T_cw=th.T_cw_C,
                 R_t=th.R_t_K_per_W, C_t=th.C_t_J_per_K)
    p_st, T_tr, warm_cut = _stack_loop(sk, np.ascontiguousarray(heat.q, dtype=float),
                                       np.ascontiguousarray(tr.p_stack_w, dtype=float),
                                       np.ascontiguousarray(on, dtype=np.bool_),
                                       np.ascontiguousarray(t_amb_h, dtype=float), T,
                                       float(lim.p_rated_pu * P))
    I = np.where(on, sm.currents_A(p_st, T_tr), 0.0)
    avail_w = np.interp(p_wind, ac_w, st_w).clip(0.0)
    rec = {"v": v, "I": I, "term": p_wind / P, "pot": avail_w / P, "p": np.where(on, p_st, 0.0) / P,
           "shaft": tr.p_load_w / P, "pitch": (tr.curtailed_full_w + tr.curtailed_power_w) / P,
           "standby": np.zeros(n), "T": T_tr,
           "u": np.where(on, sm.cell_voltage_V(I, T_tr), 0.0),
           "h2": np.where(on, sm.h2_kg_s(I, T_tr), 0.0)}
    on_prev = np.concatenate([[False], on[:-1]])
    ev_start = on & ~on_prev
    ev_stop = on_prev & ~on
    ev_trip = tr.shed_w > 0
    cause = np.where(warm_cut > 0, CAUSES.index("warmup"), -1).astype(np.int8)
    hourly = hourly_from_trace(rec, on, np.zeros(n, dtype=bool), cause, warm_cut / P,
                               np.zeros(n), ev_start, ev_stop, ev_trip,
                               ev_start & (T_tr < th.T_hot_C), th, P)
    eta = math.sqrt(spec.rte)
    pb = tr.p_batt_w
    p_in, p_out = np.maximum(pb, 0.0), np.maximum(-pb, 0.0)
    loss = p_in * (1.0 - eta) + p_out * (1.0 / eta - 1.0)
    kwh = 1.0 / 3.6e6

    def hsum(x):
        return _per_hour(x) * kwh

    hourly.update(soc_mean=_per_hour(tr.soc, "mean"), e_batt_in_kwh=hsum(p_in),
                  e_batt_out_kwh=hsum(p_out), e_batt_loss_kwh=hsum(loss),
                  curt_bess_full_kwh=hsum(tr.curtailed_full_w),
                  curt_bess_power_kwh=hsum(tr.curtailed_power_w), e_shed_kwh=hsum(tr.shed_w))
    chunk = {"hourly": hourly, "fatigue_pu": rainflow_damage(rec["p"] / lim.p_rated_pu),
             "first_hour": h0, "hours": n_h, "wall_s": time.perf_counter() - wall0}
    soc_start = 0.5 * (spec.soc_min + spec.soc_max) if soc0 is None else float(soc0)
    life = battery_life(np.concatenate([[soc_start], tr.soc]), 1.0, aging)
    res = AnnualResult.from_chunks(cfg, wy, combine(cfg, wy, [chunk], h0), [chunk],
                                   time.perf_counter() - wall0,
                                   _detail(tr, rec, on, t0) if detail else None)
    s = res.summary
    hs = res.hourly.sum()
    s.update(scheduler="bess", chunks=1, chunk_hours=n_h, warmup_s=0,
             curtailment_kwh={"warmup": s["curtailment_kwh"]["warmup"],
                              "bess_full": float(hs["curt_bess_full_kwh"]),
                              "bess_power": float(hs["curt_bess_power_kwh"])},
             bess_kw=spec.p_kw, bess_kwh=spec.e_kwh, rte=spec.rte,
             soc_mean=float(tr.soc.mean()), e_batt_in_kwh=float(hs["e_batt_in_kwh"]),
             e_batt_out_kwh=float(hs["e_batt_out_kwh"]),
             e_batt_loss_kwh=float(hs["e_batt_loss_kwh"]),
             e_stored_delta_kwh=(float(tr.soc[-1]) - soc_start) * spec.e_kwh,
             e_load_kwh=float(tr.p_load_w.sum()) * kwh, e_shed_kwh=float(hs["e_shed_kwh"]),
             battery_life_years=float(life["life_years"]),
             battery_equivalent_full_cycles=float(life["equivalent_full_cycles"]),
             hot_window_s=hot)
    return res


def _detail(tr, rec, on, t0) -> dict:
    out = {k: np.asarray(v).copy() for k, v in rec.items()}
    out.update(t_s=np.arange(t0, t0 + on.size, dtype=float), on=on, soc=tr.soc,
               p_batt_w=tr.p_batt_w, p_load_w=tr.p_load_w, shed_w=tr.shed_w)
    return out
