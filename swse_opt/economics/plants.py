"""The LCOH of the storage-less plant and of battery-formed plants on the same wind.

:func:`compare_plants` simulates the storage-less plant (:func:`swse_opt.annual.run_annual`) and
each battery plant (:func:`swse_opt.bess.year.run_bess_year`) on the same period of the same
wind year, turns each result into a year (:func:`year_summary`), a :class:`PlantEconomics`
(:func:`plant_economics`), its cash flows, LCOH and breakdown (:mod:`.dcf`).

Two ways to a year:

* ``days``: a period from ``start_hour`` simulated at 1 s, every total scaled by
  ``8760 / hours`` (the period stands for the year: choose it long enough);
* ``representative=K``: ``K`` medoid days of the whole record
  (:func:`swse_opt.annual.representative.choose_days`, the same days for every plant), each
  simulated as one 24-h run; the year's hydrogen is the annual engine's ratio estimator
  (:func:`~swse_opt.annual.representative.estimate_total` with the quasi-steady proxy), the
  other totals (energies, curtailment, starts, hours on, voltage rise, battery damage) the
  cluster-size weighted sums, scaled from the record to 8 760 h.
"""

from __future__ import annotations

import math

import numpy as np

from ..annual import run_annual
from ..annual.representative import choose_days, estimate_total
from ..annual.wind_year import WindYear, load_wind_year
from ..bess.year import run_bess_year
from ..errors import InputError
from ..params import SystemParams, load_params
from .costs import CostSet, load_costs
from .dcf import PlantEconomics, cash_flows, lcoh, lcoh_breakdown

__all__ = ["storage_less_options", "record_days", "year_summary", "plant_economics", "compare_plants", "simulate_plants",
           "plan_plants", "simulate_plans", "simulate_sites", "compare_sites", "run_tasks",
           "price_plants", "scaled_costs", "plant_report", "parse_bess",
           "breakdown_lines", "plot_breakdown", "write_json", "YEAR_KEYS"]

#: Totals of a summary that scale with the length of the period.
YEAR_KEYS = ("h2_kg", "e_wind_kwh", "e_avail_kwh", "e_ael_kwh", "starts", "stops", "trips",
             "cold_starts", "hours_on", "e_batt_in_kwh", "e_batt_out_kwh", "e_batt_loss_kwh",
             "e_shed_kwh", "e_load_kwh", "du_mV", "hours_standby", "e_standby_kwh")


def storage_less_options(start_cost_kg: float = 0.0, cold_start_cost_kg: float | None = None,
                         standby: bool | None = None, carry_state: bool = True) -> dict:
    """The storage-less plant's :func:`~swse_opt.annual.run_annual` options for a study year.

    The compiled engine (greedy, with the start price in its kernel) and, with
    ``carry_state``, each day's chunk started from the previous day's end state (stack
    temperature, on/off state and dwell times, rotor), so that a start after a night's stop is
    priced from the stack the night left; without it each chunk starts from its own warm-up
    (what a representative day needs: it has no day before).

    Parameters
    ----------
    start_cost_kg, cold_start_cost_kg : float
        Price of a hot and a cold start (kg of hydrogen; cold default: the hot price).
    standby : bool, optional
        Hot standby instead of a cooling stop (default: on when a start costs something).
    carry_state : bool
        Carry the state from chunk to chunk.

    Returns
    -------
    dict
        Keyword arguments of ``run_annual`` (``engine``, ``carry_state``, ``standby``,
        ``scheduler_options``).
    """
    hot = float(start_cost_kg)
    cold = hot if cold_start_cost_kg is None else float(cold_start_cost_kg)
    priced = hot > 0.0 or cold > 0.0
    opts = {"engine": "compiled", "carry_state": bool(carry_state),
            "standby": priced if standby is None else bool(standby)}
    if priced:
        opts["scheduler_options"] = {"start_cost_kg": hot, "cold_start_cost_kg": cold}
    return opts


def record_days(wind_year) -> float:
    """Days of a wind year's record (its hours / 24): the period of a whole-year run."""
    wy = wind_year if isinstance(wind_year, WindYear) else load_wind_year(wind_year)
    return float(np.size(wy.v_mps)) / 24.0


def _mean_cell_voltage(hourly) -> float:
    """Mean cell voltage weighted by the electrolyzer energy (V)."""
    u = hourly["u_cell_V"].to_numpy(dtype=float)
    w = hourly["e_ael_kwh"].to_numpy(dtype=float)
    ok = np.isfinite(u) & (w > 0)
    return float(np.sum(u[ok] * w[ok]) / np.sum(w[ok])) if ok.any() else float("nan")


def year_summary(results, weights=None, h2_year_kg: float | None = None,
                 record_hours: float | None = None) -> dict:
    """A year's totals from one simulated period or from representative days.

    Parameters
    ----------
    results : AnnualResult or list of AnnualResult
        One period, or the medoid days.
    weights : array_like, optional
        Days each medoid stands for (with a list of results).
    h2_year_kg : float, optional
        The year's hydrogen from the ratio estimator (kg over ``record_hours``).
    record_hours : float, optional
        Hours the weighted days stand for (default ``24 * sum(weights)``).

    Returns
    -------
    dict
        :data:`YEAR_KEYS` per 8 760 h, ``curtailment_kwh`` (by cause, per year),
        ``u_cell_V`` (energy-weighted mean), ``du_mV_per_year``, ``stack_life_years``,
        ``eol_rise_mV``, ``battery_life_years`` (battery plants), ``simulated_hours``.
    """
    res = results if isinstance(results, (list, tuple)) else [results]
    w = np.ones(len(res)) if weights is None else np.asarray(weights, dtype=float)
    hours = float(sum(wi * r.summary["hours"] for wi, r in zip(w, res, strict=True)))
    rec_h = hours if record_hours is None else float(record_hours)
    f = 8760.0 / rec_h
    s0 = res[0].summary
    out = {}
    for k in YEAR_KEYS:
        if k in s0:
            out[k] = f * float(sum(wi * r.summary[k] for wi, r in zip(w, res, strict=True)))
    if h2_year_kg is not None:
        out["h2_kg"] = float(h2_year_kg) * 8760.0 / rec_h
    out["curtailment_kwh"] = {c: f * float(sum(wi * r.summary["curtailment_kwh"][c]
                                               for wi, r in zip(w, res, strict=True)))
                              for c in s0["curtailment_kwh"]}
    uw = [(wi * r.summary["e_ael_kwh"], _mean_cell_voltage(r.hourly)) for wi, r in zip(w, res, strict=True)]
    num = sum(a * u for a, u in uw if a > 0 and math.isfinite(u))
    den = sum(a for a, u in uw if a > 0 and math.isfinite(u))
    out["u_cell_V"] = num / den if den > 0 else float("nan")
    out["du_mV_per_year"] = out["du_mV"]
    eol = float(s0["eol_rise_mV"])
    out["eol_rise_mV"] = eol
    out["stack_life_years"] = eol / out["du_mV_per_year"] if out["du_mV_per_year"] > 0 else math.inf
    if "battery_life_years" in s0:
        # the damage rate of each day is 1 / life: weighted mean of the rates
        rate = sum(wi * r.summary["hours"] / r.summary["battery_life_years"]
                   for wi, r in zip(w, res, strict=True)) / hours
        out["battery_life_years"] = 1.0 / rate if rate > 0 else math.inf
        out["bess_kw"], out["bess_kwh"] = float(s0["bess_kw"]), float(s0["bess_kwh"])
    out["simulated_hours"] = float(sum(r.summary["hours"] for r in res))
    return out


def plant_economics(params, year: dict) -> PlantEconomics:
    """The :class:`PlantEconomics` of a plant's :func:`year_summary`.

    The turbine rating is the set's base power ``P_base`` (W -> kW), the electrolyzer's its
    ``[electrolyzer] P_rated``; the battery's nameplate energy is costed.
    """
    if not year["h2_kg"] > 0:
        raise InputError("the plant made no hydrogen in the simulated period: its LCOH is "
                         "undefined (choose a longer or windier period)")
    u = year["u_cell_V"]
    return PlantEconomics(
        wind_kw=params.P_base / 1e3, ael_kw=params.electrolyzer.P_rated / 1e3,
        h2_kg_first_year=year["h2_kg"], cell_voltage_v=u,
        degradation_v_per_year=year["du_mV_per_year"] / 1e3,
        stack_life_years=year["stack_life_years"],
        bess_kw=year.get("bess_kw", 0.0), bess_kwh=year.get("bess_kwh", 0.0),
        bess_life_years=year.get("battery_life_years", math.inf))


def plant_report(name: str, params, year: dict, costs: CostSet) -> dict:
    """One plant's LCOH, cash flows, breakdown and year summary (JSON-ready).

    Returns
    -------
    dict
        ``name``, ``lcoh_per_kg``, ``discount_rate``, ``currency``, ``cash_flows`` (list of
        ``{year, capex, opex, replacement, h2_kg}``), ``breakdown`` (currency/kg by item),
        ``bess_capex_share`` (-), ``economics`` (the :class:`PlantEconomics` fields) and
        ``summary`` (the year).
    """
    from dataclasses import asdict

    pe = plant_economics(params, year)
    rows = cash_flows(pe, costs)
    r = costs.finance.discount_rate
    capex = {k: sum(row.detail.get("capex", {}).get(k, 0.0) for row in rows)
             for k in ("wind", "electrolyzer", "bess")}
    total = sum(capex.values())
    return {"name": name, "lcoh_per_kg": lcoh(rows, r), "discount_rate": r,
            "currency": costs.currency,
            "cash_flows": [{"year": row.year, "capex": row.capex, "opex": row.opex,
                            "replacement": row.replacement, "h2_kg": row.h2_kg} for row in rows],
            "breakdown": lcoh_breakdown(rows, r),
            "capex": capex, "bess_capex_share": capex["bess"] / total if total > 0 else 0.0,
            "economics": {k: (v if math.isfinite(v) else None) for k, v in asdict(pe).items()},
            "summary": _jsonable(year)}


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (np.floating, np.integer)):
        return _jsonable(x.item())
    return x


def write_json(obj, path) -> None:
    """Write a report (:func:`compare_plants`, :func:`~.sizing.size_search`) as JSON, non-finite
    numbers as null."""
    import json

    with open(path, "w", encoding="utf-8") as f:
        json.dump(_jsonable(obj), f, indent=1)


def parse_bess(text: str):
    """``"KW,KWH"`` -> :class:`~swse_opt.bess.plant.BessSpec` (one-line error otherwise)."""
    from ..bess.plant import BessSpec

    parts = str(text).split(",")
    try:
        kw, kwh = (float(x) for x in parts)
    except ValueError:
        raise InputError(f"--bess {text!r}: give the battery as KW,KWH (two numbers, e.g. "
                         "1500,375)") from None
    if not (kw > 0 and kwh > 0 and math.isfinite(kw) and math.isfinite(kwh)):
        raise InputError(f"--bess {text!r}: power and energy must be finite and > 0 "
                         "(kW, kWh)")
    return BessSpec(kw, kwh)


def _run_plant(p, wy, spec, scheduler: str, kw: dict):
    """One simulated period of one plant: the annual engine (``spec`` None, 1 h warm-up) or the
    battery plant. A module-level function so that an executor can pickle it."""
    if spec is None:
        return run_annual(p, wy, scheduler, warmup_s=3600, **kw)
    return run_bess_year(p, wy, spec, **kw)


def plan_plants(params, wind_year, bess_specs=(), days: float | None = None,
                representative: int | None = None, start_hour: int = 0, seed: int = 0,
                turbulence="A", scheduler: str = "greedy", storage_less: bool = True,
                annual_options: dict | None = None) -> dict:
    """What :func:`simulate_plants` runs for one wind year: the plants and their periods.

    Parameters are those of :func:`simulate_plants`; ``annual_options`` are further keyword
    arguments of the storage-less plant's :func:`~swse_opt.annual.run_annual` (e.g.
    ``scheduler_options={"start_cost_kg": ...}``, ``standby=True``). The representative days
    are chosen here (the same days for every plant).

    Returns
    -------
    dict
        ``params``, ``wind_year`` (the loaded :class:`WindYear`), ``method``, ``plants``
        (list of ``(name, BessSpec or None)``, the storage-less plant first), ``periods``
        (list of keyword dicts, one simulated run each: the same for every plant), ``rep``
        (the representative days or None), ``scheduler``.
    """
    p = params if isinstance(params, SystemParams) else load_params(params)
    if days is not None and representative is not None:
        raise InputError("give --days or --representative, not both")
    wind = dict(seed=seed, turbulence=turbulence)
    rep = None
    if representative is not None:
        k = int(representative)
        if k < 1:
            raise InputError(f"representative = {representative!r} must be >= 1 days")
        p, wy, rep = choose_days(p, wind_year, k, **wind)
        periods = [dict(hours=24, start_hour=24 * int(d), **wind) for d in rep.days]
        method = {"kind": "representative", "days": [int(d) for d in rep.days],
                  "weights": [float(x) for x in rep.weights],
                  "estimator": "ratio (hydrogen) on the quasi-steady proxy; weighted sums "
                               "(other totals)", "record_days": int(rep.proxy.size)}
    else:
        wy = wind_year if isinstance(wind_year, WindYear) else load_wind_year(wind_year)
        d = 7.0 if days is None else float(days)
        periods = [dict(days=d, start_hour=int(start_hour), **wind)]
        method = {"kind": "period", "days": d, "start_hour": int(start_hour),
                  "estimator": "totals scaled by 8760 h / simulated hours"}
    plants = [("storage-less", None)] if storage_less else []
    plants += [(f"bess {s.p_kw:g} kW / {s.e_kwh:g} kWh", s) for s in bess_specs]
    return {"params": p, "wind_year": wy, "method": method, "plants": plants,
            "periods": periods, "rep": rep, "scheduler": scheduler,
            "annual_options": dict(annual_options or {})}


def _finish(plan: dict, runs: list) -> dict:
    """The :func:`simulate_plants` dict of a plan from its runs (plant-major order)."""
    rep, n = plan["rep"], len(plan["periods"])
    years = []
    for i, (name, _) in enumerate(plan["plants"]):
        res = runs[i * n:(i + 1) * n]
        if rep is None:
            years.append((name, year_summary(res[0])))
        else:
            h2 = estimate_total(rep, [r.summary["h2_kg"] for r in res], "ratio")
            years.append((name, year_summary(res, rep.weights, h2, 24.0 * rep.proxy.size)))
    return {"years": years, "method": plan["method"], "params": plan["params"],
            "wind": str(plan["wind_year"].source)}


def run_tasks(fn, tasks, executor=None) -> list:
    """``[fn(*t) for t in tasks]`` in this process (``executor`` None) or on ``executor``
    (anything with ``submit(fn, *args) -> future``: :func:`swse_opt.control.make_executor`),
    the results in the order of ``tasks`` whatever the executor."""
    if executor is None:
        return [fn(*t) for t in tasks]
    futures = [executor.submit(fn, *t) for t in tasks]
    return [f.result() for f in futures]


def _run_key(p, wy, spec, scheduler: str, kw: dict) -> str:
    """A file name for one run: a hash of everything the run depends on."""
    import hashlib
    import json

    kw = {k: v for k, v in kw.items() if k != "progress"}
    text = json.dumps([repr(p), str(wy.source), repr(spec), scheduler, _jsonable(kw)],
                      sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32] + ".pkl"


def _run_cached(path, p, wy, spec, scheduler: str, kw: dict):
    """:func:`_run_plant`, its result kept in (and read back from) the pickle ``path``."""
    import os
    import pickle

    if os.path.isfile(path):
        with open(path, "rb") as f:
            return pickle.load(f)
    res = _run_plant(p, wy, spec, scheduler, kw)
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "wb") as f:
        pickle.dump(res, f)
    os.replace(tmp, path)                  # atomic: a killed run leaves no partial file
    return res


def simulate_plans(plans, executor=None, progress: bool = False, cache_dir=None) -> list[dict]:
    """Simulate every run of every :func:`plan_plants` plan, on ``executor`` (one task per
    plant and period: see :func:`run_tasks`), and form each plan's years.

    Each run depends only on its plant, period and wind (the engine's turbulence is seeded),
    so the result is the same serially and on any executor. ``progress`` shows the engine's
    bar (serial runs only). ``cache_dir``: each finished run is kept there (one pickle, named
    by a hash of its parameter set, wind, plant, scheduler and options) and a run found there
    is not simulated again (a long study resumed after an interruption).
    """
    tasks, sizes = [], []
    for pl in plans:
        for _, spec in pl["plants"]:
            for kw in pl["periods"]:
                if spec is None:
                    if executor is None:
                        kw = {**kw, "progress": progress}
                    kw = {**kw, **pl["annual_options"]}
                tasks.append((pl["params"], pl["wind_year"], spec, pl["scheduler"], kw))
        sizes.append(len(pl["plants"]) * len(pl["periods"]))
    if cache_dir is None:
        runs = run_tasks(_run_plant, tasks, executor)
    else:
        import os

        os.makedirs(cache_dir, exist_ok=True)
        runs = run_tasks(_run_cached, [(os.path.join(str(cache_dir), _run_key(*t)), *t)
                                       for t in tasks], executor)
    out, i = [], 0
    for pl, n in zip(plans, sizes, strict=True):
        out.append(_finish(pl, runs[i:i + n]))
        i += n
    return out


def simulate_plants(params, wind_year, bess_specs=(), days: float | None = None,
                    representative: int | None = None, start_hour: int = 0, seed: int = 0,
                    turbulence="A", scheduler: str = "greedy", storage_less: bool = True,
                    progress: bool = False, executor=None,
                    annual_options: dict | None = None) -> dict:
    """The year of the storage-less plant and of each battery plant on the same wind.

    Parameters
    ----------
    params : str or SystemParams
    wind_year : WindYear, path or None
    bess_specs : sequence of BessSpec
    days : float, optional
        Simulate this many days from ``start_hour`` and scale to a year (default 7 when
        ``representative`` is not given).
    representative : int, optional
        Use this many representative days of the whole record instead.
    seed, turbulence : wind (the engine's).
    scheduler : str
        The storage-less plant's scheduler.
    storage_less : bool
        Include the storage-less plant.
    progress : bool
        The engine's progress bar (serial only).
    executor : optional
        Where the runs go (:func:`simulate_plans`); None: this process.
    annual_options : dict, optional
        Further options of the storage-less plant's run (:func:`plan_plants`), e.g.
        :func:`storage_less_options`.

    Returns
    -------
    dict
        ``years`` (list of ``(name, year_summary)``, the storage-less plant first),
        ``method`` (how the year was formed), ``params`` (the SystemParams), ``wind``.
    """
    plan = plan_plants(params, wind_year, bess_specs, days, representative, start_hour, seed,
                       turbulence, scheduler, storage_less, annual_options)
    return simulate_plans([plan], executor, progress)[0]


def simulate_sites(params, wind_years, bess_specs=(), executor=None, progress: bool = False,
                   **options) -> list[dict]:
    """:func:`simulate_plants` of every wind year (years of a site, or sites) in one batch of
    runs on ``executor``; ``options`` as :func:`plan_plants`. Returns one dict per wind year,
    in order."""
    plans = [plan_plants(params, wy, bess_specs, **options) for wy in wind_years]
    return simulate_plans(plans, executor, progress)


def price_plants(sim: dict, costs) -> dict:
    """LCOH reports of :func:`simulate_plants`'s years under ``costs`` (name, path or
    CostSet): ``plants`` (list of :func:`plant_report`), ``method``, ``params``, ``costs``,
    ``wind``."""
    cs = costs if isinstance(costs, CostSet) else load_costs(costs)
    p = sim["params"]
    return {"plants": [plant_report(n, p, y, cs) for n, y in sim["years"]],
            "method": sim["method"], "params": p.name, "costs": cs.name, "wind": sim["wind"]}


def compare_plants(params, wind_year, costs, bess_specs=(), **options) -> dict:
    """:func:`price_plants` of :func:`simulate_plants` (``options`` passed on); the cost set is
    loaded first so that a bad one fails before the simulation."""
    cs = costs if isinstance(costs, CostSet) else load_costs(costs)
    return price_plants(simulate_plants(params, wind_year, bess_specs, **options), cs)


def compare_sites(params, wind_years, costs, bess_specs=(), executor=None, **options) -> list:
    """:func:`price_plants` of :func:`simulate_sites`: one report per wind year, the runs of
    all of them on ``executor``."""
    cs = costs if isinstance(costs, CostSet) else load_costs(costs)
    return [price_plants(sim, cs)
            for sim in simulate_sites(params, wind_years, bess_specs, executor, **options)]


def scaled_costs(costs: CostSet, bess_factor: float) -> CostSet:
    """``costs`` with the battery's power and energy CAPEX times ``bess_factor``."""
    import dataclasses

    b = costs.bess
    nb = dataclasses.replace(b, capex_power=b.capex_power * bess_factor,
                             capex_energy=b.capex_energy * bess_factor)
    return dataclasses.replace(costs, bess=nb, name=f"{costs.name} (battery x{bess_factor:g})")


_ITEMS = ("capex wind", "capex electrolyzer", "capex bess", "opex wind", "opex electrolyzer",
          "opex bess", "opex water", "replacement stack", "replacement bess")


def breakdown_lines(report: dict) -> list[str]:
    """A text table of each plant's LCOH breakdown (currency/kg) and its year."""
    plants = report["plants"]
    cur = plants[0]["currency"] if plants else ""
    w = max(14, *(len(pl["name"]) for pl in plants)) if plants else 14
    head = f"{'item (' + cur + '/kg)':<22}" + "".join(f"{pl['name']:>{w + 2}}" for pl in plants)
    lines = [head, "-" * len(head)]
    for it in _ITEMS:
        lines.append(f"{it:<22}" + "".join(f"{pl['breakdown'].get(it, 0.0):>{w + 2}.3f}"
                                           for pl in plants))
    lines.append("-" * len(head))
    lines.append(f"{'LCOH':<22}" + "".join(f"{pl['lcoh_per_kg']:>{w + 2}.3f}" for pl in plants))
    rows = [("H2 (t/yr)", lambda s: s["h2_kg"] / 1e3, ".1f"),
            ("starts (/yr)", lambda s: s["starts"], ".0f"),
            ("stack life (yr)", lambda s: s["stack_life_years"], ".2f"),
            ("battery life (yr)", lambda s: s.get("battery_life_years"), ".2f")]
    for label, fn, fmt in rows:
        cells = []
        for pl in plants:
            v = fn(pl["summary"])
            cells.append(f"{'-' if v is None else format(v, fmt):>{w + 2}}")
        lines.append(f"{label:<22}" + "".join(cells))
    lines.append(f"{'battery share CAPEX':<22}" + "".join(
        f"{100 * pl['bess_capex_share']:>{w + 1}.1f}%" for pl in plants))
    return lines


def _breakdown_axes(ax, report: dict, title: str) -> None:
    plants = report["plants"]
    x = np.arange(len(plants))
    bottom = np.zeros(len(plants))
    for it in _ITEMS:
        h = np.array([pl["breakdown"].get(it, 0.0) for pl in plants])
        if np.any(h > 0):
            ax.bar(x, h, bottom=bottom, label=it, width=0.6)
            bottom += h
    ax.set_xticks(x, [pl["name"].replace(" / ", "\n") for pl in plants], fontsize=8)
    ax.set_ylabel(f"LCOH ({plants[0]['currency']}/kg)" if plants else "LCOH")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))


def plot_breakdown(report, path) -> None:
    """Stacked bars of each plant's LCOH by item (currency/kg), written to ``path``;
    ``report`` is one :func:`price_plants` report or a list of them (one panel each)."""
    import os

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reps = report if isinstance(report, (list, tuple)) else [report]
    n = max(len(r["plants"]) for r in reps)
    fig, axes = plt.subplots(1, len(reps), figsize=((3.6 + 1.4 * n) * len(reps), 4.2),
                             squeeze=False)
    for ax, r in zip(axes[0], reps, strict=True):
        where = f", {os.path.basename(r['wind'])}" if len(reps) > 1 else ""
        _breakdown_axes(ax, r, f"{r['params']}, costs {r['costs']}{where}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
