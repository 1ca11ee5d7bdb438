"""Study: LCOH of the storage-less plant against battery-formed plants, two sites, two cost sets,
on whole years, with a start-price sweep of the storage-less plant.

Two real wind years shipped with pvlib (``703165TY.csv``, Sand Point AK, windy; ``723170TYA.CSV``,
Greensboro NC, a low-wind site), the ``paper-1p5mw`` plant (the paper's set: its analytic Cp
lets the annual engine run its compiled kernel), and:

* the storage-less plant (the annual engine, greedy scheduler, compiled, **the whole TMY3 year
  at 1 s with the state carried from day to day**: :func:`swse_opt.economics.plants.
  storage_less_options`) at a sweep of start prices ``s x`` the derived price (``--s``, default
  0, 0.01, 0.03, 0.1, 0.3, 1; hot and cold both scaled; hot standby for ``s > 0``), the derived
  price the hot and cold price of :func:`swse_opt.annual.degradation.start_price_kg` with the
  inputs ``benchmarks/bench_starts.py`` derives for a site (``price_inputs``) under
  ``current-global``;
* battery-formed plants of 0.25, 0.5 and 1 h at the electrolyzer rating (inverter at the
  rating), the whole year too (:func:`swse_opt.bess.year.run_bess_year`, one pass);

each priced under ``current-global`` and ``low-cost`` and with the battery CAPEX x0.5, x1 and
x2 (re-pricing, no re-simulation). The storage-less plant's LCOH per site and cost set is that
of its LCOH-minimising ``s``.

``--compare-k K`` (default 4) also forms the year of the battery plants ``--compare-bess``
(default 0.5 h) and of the storage-less plant at the factors ``--compare-s`` (default 0) from
``K`` representative days
(PAM k-medoids on daily wind statistics; hydrogen by the annual engine's ratio estimator,
other totals by cluster-weighted sums; each day a 24-h run from its own warm-up) and records
how far that estimate is from the whole year. ``--k K`` makes the representative days the
study's method instead (the old default); ``--days N`` simulates the first ``N`` days of each
year and scales them (for development). Every run (plant, period, site) is one task on
``--jobs`` processes (:func:`swse_opt.control.make_executor`).

Writes ``benchmarks/results/lcoh_study.json`` and ``.csv`` (machine, load average, date) and
renders the results block of ``docs/lcoh.md``.

Run: ``nice python benchmarks/bench_lcoh.py [--jobs 2] [--s 0,0.01,0.03,0.1,0.3,1]
[--compare-k 4] [--days N | --k K]``.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import os
import platform
import time
from pathlib import Path

SITES = {"Sand Point AK (703165TY)": "703165TY.csv",
         "Greensboro NC (723170TYA)": "723170TYA.CSV"}
HOURS = (0.25, 0.5, 1.0)
COSTS = ("current-global", "low-cost")
BESS_FACTORS = (0.5, 1.0, 2.0)
PARAMS = "paper-1p5mw"
PRICE_COSTS = "current-global"
STORAGE_LESS = "storage-less"
SWEEP = "0,0.01,0.03,0.1,0.3,1"


def derived_prices(params, wind_path: str) -> dict:
    """The derived start price of a site (``bench_starts.price_inputs``) under every cost set."""
    from bench_starts import price_inputs  # the benchmarks folder is on sys.path

    from swse_opt.annual import load_wind_year
    from swse_opt.annual.degradation import DegradationParams
    from swse_opt.economics.costs import load_costs

    wy, deg = load_wind_year(wind_path), DegradationParams()
    return {c: price_inputs(params, wy, load_costs(c), deg) for c in COSTS}


def sweep_options(by_costs: dict, s: float, carry_state: bool) -> tuple[dict, dict]:
    """The storage-less plant's engine options at ``s`` x the derived price (under
    :data:`PRICE_COSTS`), and what they are. Returns ``(annual_options, description)``."""
    from swse_opt.economics.plants import storage_less_options

    if not (s >= 0.0):
        raise SystemExit(f"bench_lcoh: --s {s!r}: a price factor must be >= 0")
    pi = by_costs[PRICE_COSTS]
    hot, cold = s * float(pi["hot_kg"]), s * float(pi["cold_kg"])
    opts = storage_less_options(hot, cold, carry_state=carry_state)
    return opts, {"s": s, "start_cost_kg": hot, "cold_start_cost_kg": cold,
                  "standby": opts["standby"], "costs": PRICE_COSTS,
                  "derived_hot_kg": float(pi["hot_kg"]), "derived_cold_kg": float(pi["cold_kg"]),
                  "by_costs": by_costs}


def run_order(s_values, hours) -> list[tuple[str, float]]:
    """The order of the runs (each over both sites): the storage-less plant at the first two
    start-price factors, the middle battery, the third factor, the other batteries, the rest
    of the factors; so that a study cut short by its time budget has the most telling runs
    (``--cache-dir`` keeps every finished one)."""
    s_values, hours = list(s_values), list(hours)
    mid = hours[len(hours) // 2]
    order = [("s", x) for x in s_values[:2]] + [("bess", mid)]
    order += [("s", x) for x in s_values[2:3]] + [("bess", h) for h in hours if h != mid]
    return order + [("s", x) for x in s_values[3:]]


def _name(desc: dict) -> str:
    return f"{STORAGE_LESS}, s = {desc['s']:g}"


def _group(index, sims, p, specs, hours) -> tuple[dict, list]:
    """Price the simulated years of one method (whole years or representative days): per
    site the plants' reports under every cost set and battery factor, and the CSV rows."""
    from swse_opt.economics.costs import load_costs
    from swse_opt.economics.plants import _jsonable, price_plants, scaled_costs

    rows, sites = [], {}
    for (site, desc), sim in zip(index, sims, strict=True):
        d = sites.setdefault(site, {"wind": sim["wind"], "method": sim["method"], "cases": {},
                                    "years": [], "battery_h": [], "s": []})
        assert d["method"] == sim["method"], "the plants of a site must share their periods"
        for name, y in sim["years"]:
            bess = name != STORAGE_LESS
            nm = name if bess else _name(desc)
            if not y["h2_kg"] > 0:      # no start in the simulated period: no LCOH to price
                d.setdefault("no_hydrogen", []).append({"name": nm, "s": None if bess else desc["s"],
                                                        "summary": _jsonable(y)})
                continue
            d["years"].append((nm, y))
            d["battery_h"].append(hours[[s.e_kwh for s in specs].index(y["bess_kwh"])]
                                  if bess else 0.0)
            d["s"].append(None if bess else desc["s"])
    for site, d in sites.items():
        order = sorted(range(len(d["years"])), key=lambda i: (d["battery_h"][i], d["s"][i] or 0.0))
        for k in ("years", "battery_h", "s"):
            d[k] = [d[k][i] for i in order]
        sim = {"years": d["years"], "method": d["method"], "params": p, "wind": d["wind"]}
        for cname in COSTS:
            base = load_costs(cname)
            for fac in BESS_FACTORS:
                rep = price_plants(sim, base if fac == 1.0 else scaled_costs(base, fac))
                d["cases"][f"{cname} battery x{fac:g}"] = rep["plants"]
                for pl, h, s_ in zip(rep["plants"], d["battery_h"], d["s"], strict=True):
                    s = pl["summary"]
                    rows.append({"site": site, "method": d["method"]["kind"], "costs": cname,
                                 "battery_price_factor": fac, "plant": pl["name"],
                                 "battery_h": h, "start_price_factor": s_,
                                 "lcoh_per_kg": pl["lcoh_per_kg"],
                                 "h2_t_per_year": s["h2_kg"] / 1e3,
                                 "starts_per_year": s["starts"],
                                 "cold_starts_per_year": s["cold_starts"],
                                 "trips_per_year": s["trips"],
                                 "stack_life_years": s["stack_life_years"],
                                 "battery_life_years": s.get("battery_life_years"),
                                 "bess_capex_share": pl["bess_capex_share"],
                                 **{f"curt_{c}_mwh": v / 1e3
                                    for c, v in s["curtailment_kwh"].items()},
                                 "e_wind_mwh": s["e_wind_kwh"] / 1e3,
                                 "e_ael_mwh": s["e_ael_kwh"] / 1e3})
        d["best_s"] = {c: best_s(d, c) for c in COSTS}
        del d["years"]
    return sites, rows


def best_s(d: dict, cname: str):
    """The LCOH-minimising start-price factor of a site's storage-less plants under a cost set
    (battery price x1), None when none made hydrogen."""
    pl = d["cases"][f"{cname} battery x1"]
    cand = [(p["lcoh_per_kg"], s) for p, s in zip(pl, d["s"], strict=True) if s is not None]
    return min(cand)[1] if cand else None


def representative_check(whole: dict, rep: dict) -> dict:
    """Per site and plant, the representative-day estimate against the whole year: hydrogen,
    starts, stack life and LCOH (current-global, battery x1), and their relative differences
    (representative / whole - 1)."""
    out = {}
    for site, dw in whole.items():
        dr = rep.get(site)
        if dr is None:
            continue
        cw = {p["name"]: p for p in dw["cases"]["current-global battery x1"]}
        cr = {p["name"]: p for p in dr["cases"]["current-global battery x1"]}
        none_r = {q["name"] for q in dr.get("no_hydrogen", [])}
        rows = []
        for name, pw in cw.items():
            sw = pw["summary"]
            w = {"h2_kg": sw["h2_kg"], "starts": sw["starts"],
                 "stack_life_years": sw["stack_life_years"], "lcoh_per_kg": pw["lcoh_per_kg"]}
            if name in cr:
                sr = cr[name]["summary"]
                r = {"h2_kg": sr["h2_kg"], "starts": sr["starts"],
                     "stack_life_years": sr["stack_life_years"],
                     "lcoh_per_kg": cr[name]["lcoh_per_kg"]}
            elif name in none_r:
                r = {"h2_kg": 0.0, "starts": 0.0, "stack_life_years": None, "lcoh_per_kg": None}
            else:
                continue
            rel = {k: (r[k] / w[k] - 1.0 if r[k] is not None and w[k] else None) for k in w}
            rows.append({"plant": name, "whole": w, "representative": r, "relative": rel})
        out[site] = {"days": dr["method"].get("days"), "rows": rows}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--s", default=SWEEP, help="start-price factors of the storage-less plant "
                    "(x the derived price), comma-separated, run in this order (the battery "
                    "plants with the first)")
    ap.add_argument("--days", type=float, default=None,
                    help="simulate the first N days of each year, scaled (default: the whole "
                    "record)")
    ap.add_argument("--k", type=int, default=None,
                    help="instead of whole years: K representative days per year")
    ap.add_argument("--compare-k", type=int, default=4,
                    help="also estimate every year from K representative days and record the "
                    "difference (0: no)")
    ap.add_argument("--compare-s", default="0",
                    help="the start-price factors estimated from representative days too")
    ap.add_argument("--battery-hours", default=",".join(f"{h:g}" for h in HOURS),
                    help="the battery plants: hours of the electrolyzer's rating")
    ap.add_argument("--compare-bess", default="0.5",
                    help="the battery plants (hours) estimated from representative days too")
    ap.add_argument("--rep-after", type=int, default=4,
                    help="run the representative days after this many entries of the run order")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cache-dir", default=None,
                    help="keep each finished run there and reuse it (resume, re-price)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "lcoh_study.json"))
    ap.add_argument("--page", default=str(Path(__file__).parents[1] / "docs" / "lcoh.md"))
    args = ap.parse_args(argv)
    if args.k is not None and args.days is not None:
        raise SystemExit("bench_lcoh: give --days or --k, not both")
    s_values = [float(x) for x in args.s.split(",")]
    s_compare = [float(x) for x in args.compare_s.split(",")]
    b_compare = [float(x) for x in args.compare_bess.split(",")]

    import pvlib

    from swse_opt import load_params
    from swse_opt.bess.year import bess_spec_hours
    from swse_opt.control import make_executor
    from swse_opt.economics.plants import plan_plants, record_days, simulate_plans, write_json
    from swse_opt.economics.report import update_page

    load0 = os.getloadavg()
    t0, c0 = time.perf_counter(), time.process_time()
    p = load_params(PARAMS)
    hours = [float(x) for x in args.battery_hours.split(",")]
    specs = [bess_spec_hours(p, h) for h in hours]
    data = Path(pvlib.__file__).parent / "data"
    whole = args.k is None
    methods = ["main"] + (["rep"] if whole and args.compare_k > 0 else [])
    plans = {m: [] for m in methods}
    index = {m: [] for m in methods}
    prices = {}
    paths = {site: str(data / fname) for site, fname in SITES.items()}
    for site, path in paths.items():
        prices[site] = derived_prices(p, path)
    for m in methods:
        rep_days = m == "rep" or not whole
        for kind, x in run_order(s_values, hours):
            if m == "rep" and x not in (s_compare if kind == "s" else b_compare):
                continue
            for site, path in paths.items():
                opts, desc = sweep_options(prices[site], x if kind == "s" else 0.0,
                                           carry_state=not rep_days)
                period = ({"representative": args.k if m == "main" else args.compare_k}
                          if rep_days else
                          {"days": args.days if args.days is not None else record_days(path)})
                bess = [specs[hours.index(x)]] if kind == "bess" else []
                plans[m].append(plan_plants(p, path, bess, seed=args.seed,
                                            storage_less=kind == "s", annual_options=opts,
                                            **period))
                index[m].append((site, desc))
    # one batch in the run order, the representative days after its first --rep-after
    # entries (both sites each)
    cut = len(SITES) * max(int(args.rep_after), 0)
    allp = plans["main"][:cut] + plans.get("rep", []) + plans["main"][cut:]
    ex, close = make_executor("processes" if args.jobs > 1 else "local", args.jobs)
    try:
        sims_flat = simulate_plans(allp, ex, cache_dir=args.cache_dir)
    finally:
        close()
    n_rep = len(plans.get("rep", []))
    sims = {"main": sims_flat[:cut] + sims_flat[cut + n_rep:],
            "rep": sims_flat[cut:cut + n_rep]}
    cpu_parent = time.process_time() - c0
    sites, rows = _group(index["main"], sims["main"], p, specs, hours)
    check = None
    if "rep" in methods:
        rsites, rrows = _group(index["rep"], sims["rep"], p, specs, hours)
        check = representative_check(sites, rsites)
        rows += rrows
    if whole:
        est = ("whole years" if args.days is None else f"the first {args.days:g} days, "
               "scaled to 8 760 h") + (": 1-s compiled engine, the storage-less plant's state "
                                        "carried from day to day")
    else:
        est = ("representative days (PAM k-medoids); hydrogen by the ratio estimator on the "
               "quasi-steady proxy, other totals by cluster-weighted sums")
    res = {"date": datetime.datetime.now(datetime.UTC).isoformat(),
           "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "python": platform.python_version()},
           "load_average_before": load0, "load_average_after": os.getloadavg(),
           "wall_s": time.perf_counter() - t0, "cpu_s_parent": cpu_parent, "jobs": args.jobs,
           "params": PARAMS, "whole_year": whole and args.days is None, "days": args.days,
           "k_days": args.k, "compare_k": args.compare_k if "rep" in methods else None,
           "compare_s": s_compare if "rep" in methods else None,
           "compare_bess_hours": b_compare if "rep" in methods else None,
           "seed": args.seed, "battery_hours": hours, "cost_sets": list(COSTS),
           "battery_price_factors": list(BESS_FACTORS), "start_price_factors": sorted(s_values),
           "start_price_costs": PRICE_COSTS,
           "derived_start_price": {site: {c: {k: v[k] for k in ("hot_kg", "cold_kg")}
                                          for c, v in bc.items()}
                                   for site, bc in prices.items()},
           "estimator": est, "sites": sites, "representative_check": check}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(res, out)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, keys)
        wr.writeheader()
        wr.writerows(rows)
    print(f"wrote {out} and {out.with_suffix('.csv')} in {res['wall_s']:.0f} s")
    if update_page(args.page, out):
        print(f"updated {args.page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
