"""Every scheduler on the wind suite, against the offline optimum and the valid bound.

paper-1p5mw, perfect forecast, dt = 1 s, the README hydrogen table's settings
(:func:`swse_opt.studies.hydrogen.default_schedulers`), on the suite of
:func:`swse_opt.studies.wind_suite.suite_winds` (seeded winds the schedulers were not tuned
on, and windows of the TMY3 year in pvlib's data). Per wind and scheduler: hydrogen, % of the
offline optimum (:func:`~swse_opt.scheduling.offline_optimum`: DP-ranked patterns, multi-start,
a fixed number of NLP solves, no wall-clock budget, no scheduler's run), % of the valid upper
bound (:func:`~swse_opt.scheduling.clairvoyant_bound`, LP with the rotor's speed limits),
trips, ramp / pitch-rate / balance violations, fallbacks, median and p95 step time, and the
loss against the optimum split by step class:

* ``off_time``: steps where the optimum is on and the scheduler off (the optimum's hydrogen
  there) less the steps where the scheduler is on and the optimum off (the scheduler's);
* ``reserve``: steps both are on and the projection lowered the scheduler's power for the
  ramp-down reserve, the bridge or the minimum-on reserve (the optimum's less the scheduler's
  hydrogen there);
* ``curtailment``: the other steps both are on in which the scheduler curtailed with the pitch
  (same difference);
* ``horizon``: the rest (both on, nothing lowered or curtailed: what the look-ahead missed).

Next to the split, not a part of it (it sits in whichever class the last steps fall in): the
*end energy* (:func:`end_energy_kg`), the rotor's kinetic energy the run keeps at the end
beyond what the optimum keeps, valued at the optimum's own yield; the optimum knows the
series ends and spends it, a rolling scheduler keeps it. ``pct_of_offline_end`` is the run's
hydrogen with it credited, in % of the optimum's.

The offline optimum of a wind does not depend on the schedulers: it is cached on disk
(:func:`cached_offline`, default ``.cache/offline_optimum/`` at the repository's root, one
``.npz`` per wind) under a hash of the wind's samples, the parameter set, the optimum's settings
and the source of the modules it is computed by (:data:`OFFLINE_SOURCES`), so a rerun after a
scheduler change only reruns the schedulers (``--no-cache``: recompute; ``--offline-only``:
fill the cache and run no scheduler).

Results: ``benchmarks/results/schedulers.json`` and ``.csv`` (with machine, load average and
date), and the results section of ``docs/schedulers.md`` is rendered from them (``--render``
alone re-renders it). Run::

    nice python benchmarks/bench_schedulers.py [--winds NAME ...] [--max-solves 12]
        [--processes 2] [--no-cache | --offline-only] [--cache-dir DIR]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import inspect
import json
import os
import platform
import sys

import numpy as np

import swse_opt.scheduling as _scheduling
import swse_opt.scheduling.plant as _plant
from swse_opt.components.chain_losses import dfig_power_for_ael_pu
from swse_opt.components.rotor import kinetic_energy_pu_s
from swse_opt.params import load_params
from swse_opt.scheduling import clairvoyant_bound, offline_optimum
from swse_opt.scheduling.plant import planning_params
from swse_opt.scheduling.problem import h2_rate_kg_s_of_pu
from swse_opt.studies.hydrogen import default_schedulers
from swse_opt.studies.wind_suite import suite_winds

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
GOAL_MIN_PCT, GOAL_MEAN_PCT = 99.5, 99.7
"""Issue 21's goal: % of the offline optimum on every wind and on average."""
RESERVE_WORDS = ("ramp-down reserve", "bridge:", "minimum-on reserve", "reserve exhausted")
PARAMS = "paper-1p5mw"
CACHE_DIR = os.path.join(os.path.dirname(RESULTS), os.pardir, ".cache", "offline_optimum")
OFFLINE_SOURCES = ("offline.py", "pattern_dp.py", "bound.py", "problem.py", "hydrogen_map.py",
                   "availability.py", "limits.py", "onoff.py")
"""Modules of :mod:`swse_opt.scheduling` whose whole source enters the cache key (the optimum,
its DP patterns, the LP, the limits and the hydrogen map), and of the scheduling plant the
objects the optimum is replayed with (:data:`OFFLINE_PLANT`); a change of the component models
below them needs ``--no-cache``."""
OFFLINE_PLANT = ("SchedulingPlant", "PlantSample", "rotor_step", "initial_pitch", "power_pitch",
                 "planning_params", "planning_losses", "OMEGA_C_TOL_PU")


class CachedOffline:
    """What the benchmark reads of an :class:`~swse_opt.scheduling.OfflineResult`: hydrogen
    (kg), the on/off pattern and power (pu) per step, the replay's speed (pu, T + 1 values),
    NLP solves and the replay's violations."""

    def __init__(self, h2_kg, ael_on, p_ael_pu, omega_pu, n_solves, violations):
        self.h2_kg = float(h2_kg)
        self.omega_pu = np.asarray(omega_pu, dtype=float)
        self.ael_on = np.asarray(ael_on, dtype=bool)
        self.p_ael_pu = np.asarray(p_ael_pu, dtype=float)
        self.n_solves = int(n_solves)
        self.violations = dict(violations)


def offline_key(params, v, settings: dict) -> str:
    """Cache key (hex sha256) of the offline optimum of wind ``v`` (m/s, 1-s samples): the
    samples, the parameter set's values (``repr``), the optimum's ``settings`` and the source
    of :data:`OFFLINE_SOURCES` and :data:`OFFLINE_PLANT`."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(v, dtype="<f8").tobytes())
    h.update(repr(params).encode())
    h.update(json.dumps(settings, sort_keys=True).encode())
    base = os.path.dirname(_scheduling.__file__)
    for name in OFFLINE_SOURCES:
        with open(os.path.join(base, name), "rb") as f:
            h.update(name.encode() + f.read())
    for name in OFFLINE_PLANT:
        obj = getattr(_plant, name)
        h.update(name.encode() + (inspect.getsource(obj) if callable(obj) else repr(obj)).encode())
    return h.hexdigest()


def cached_offline(params, v, max_solves: int, cache_dir: str | None = CACHE_DIR):
    """``(result, error)`` of the offline optimum of ``v``: a :class:`CachedOffline` and "",
    or None and the error text (an unusable reference is cached as such); read from
    ``cache_dir`` when its key (:func:`offline_key`) is there, else computed and stored
    (``cache_dir=None``: computed, not stored)."""
    settings = {"max_solves": int(max_solves), "dt_s": 1.0, "compiled": True, "bound": False,
                "stored": ["h2_kg", "ael_on", "p_ael_pu", "omega_pu", "n_solves", "violations"]}
    path = None
    if cache_dir is not None:
        path = os.path.join(cache_dir, offline_key(params, v, settings) + ".npz")
        if os.path.exists(path):
            with np.load(path) as z:
                err = str(z["error"])
                if err:
                    return None, err
                return CachedOffline(float(z["h2_kg"]), z["ael_on"], z["p_ael_pu"],
                                     z["omega_pu"], int(z["n_solves"]), json.loads(str(z["violations"]))), ""
    try:
        off = offline_optimum(params, v, max_solves=max_solves, bound=False, compiled=True)
        res = CachedOffline(off.h2_kg, off.ael_on, off.p_ael_pu, off.omega_pu, off.n_solves,
                            {k: int(x) for k, x in off.violations.items()})
        err = ""
    except Exception as exc:   # noqa: BLE001 - recorded: an unusable reference is no number
        res, err = None, str(exc)
    if path is not None:
        os.makedirs(cache_dir, exist_ok=True)
        tmp = path + ".tmp.npz"
        if res is None:
            np.savez(tmp, error=err)
        else:
            np.savez(tmp, error="", h2_kg=res.h2_kg, ael_on=res.ael_on, p_ael_pu=res.p_ael_pu,
                     omega_pu=res.omega_pu, n_solves=res.n_solves, violations=json.dumps(res.violations))
        os.replace(tmp, path)
    return res, err


def end_energy_kg(params, res, off) -> float:
    """Hydrogen (kg) the rotor's kinetic energy at the end of a run is worth beyond the offline
    optimum's at the end: ``c (K(omega_run) - K(omega_opt))``, valued at the optimum's own
    yield ``c`` (its hydrogen per unit of shaft energy drawn over the wind, kg per pu s). The
    optimum knows the series ends and spends the rotor's energy before it (up to about 1.8 s
    of rated power); a rolling scheduler keeps it for what comes next."""
    pp = planning_params(params)
    on_o = np.asarray(off.ael_on, dtype=bool)
    d_o = np.where(on_o, dfig_power_for_ael_pu(np.where(on_o, off.p_ael_pu, 0.0), pp.losses),
                   0.0)
    e_o = float(np.sum(d_o)) * res.dt_s
    if e_o <= 0.0:
        return 0.0
    c = off.h2_kg / e_o
    w_s = float(res.columns["omega_end_pu"][-1])
    w_o = float(off.omega_pu[-1])
    return c * float(kinetic_energy_pu_s(pp, w_s) - kinetic_energy_pu_s(pp, w_o))


def loss_split(params, res, off) -> dict:
    """Loss (kg) of a run against the offline optimum by step class (module docstring)."""
    c = res.columns
    dt = res.dt_s
    on_s = np.asarray(c["ael_on"], dtype=bool)
    on_o = np.asarray(off.ael_on, dtype=bool)
    h_s = np.where(on_s, h2_rate_kg_s_of_pu(params, np.where(on_s, c["p_ael_pu"], 0.0)), 0) * dt
    h_o = np.where(on_o, h2_rate_kg_s_of_pu(params, np.where(on_o, off.p_ael_pu, 0.0)), 0) * dt
    msg = [str(m) for m in c["message"]]
    reserve = np.array([any(w in m for w in RESERVE_WORDS) for m in msg])
    curtailed = np.asarray(c["curtailed_pu_s"], dtype=float) > 1e-6
    both = on_s & on_o
    out = {"off_time": float(np.sum(h_o[on_o & ~on_s]) - np.sum(h_s[on_s & ~on_o])),
           "reserve": float(np.sum((h_o - h_s)[both & reserve])),
           "curtailment": float(np.sum((h_o - h_s)[both & ~reserve & curtailed]))}
    out["horizon"] = float(np.sum(h_o) - np.sum(h_s)) - sum(out.values())
    return out


def run_wind(w, max_solves: int = 12, methods=None, progress=True,
             cache_dir: str | None = CACHE_DIR) -> list[dict]:
    """Rows of one suite wind: the offline optimum's (cached, :func:`cached_offline`), then
    one per scheduler (``methods=[]``: none)."""
    p = load_params(PARAMS)
    makers = default_schedulers(p)
    methods = list(makers) if methods is None else list(methods)
    rows = []
    v = w["v"]
    base = {k: w[k] for k in ("name", "kind", "mean_mps", "ti")}
    off, off_err = cached_offline(p, v, max_solves, cache_dir)
    off_kg = off.h2_kg if off is not None else float("nan")
    bnd = clairvoyant_bound(p, v, 1.0).h2_kg
    rows.append({**base, "method": "offline optimum", "h2_kg": off_kg,
                 "pct_of_offline": 100.0 if off else float("nan"),
                 "pct_of_bound": 100.0 * off_kg / bnd, "bound_kg": bnd,
                 "offline_solves": off.n_solves if off else 0,
                 "offline_stops": int(off.violations["stops"]) if off else 0,
                 "error": off_err})
    if progress:
        print(rows[-1], flush=True)
    for m in methods:
        res = makers[m]().run(v, bound=False)
        t = res.totals
        row = {**base, "method": m, "h2_kg": t.h2_kg,
               "pct_of_offline": 100.0 * t.h2_kg / off_kg if off else float("nan"),
               "pct_of_bound": 100.0 * t.h2_kg / bnd, "bound_kg": bnd,
               "trips": t.trips, "ramp_violations": t.ramp_violations,
               "pitch_rate_violations": t.pitch_rate_violations,
               "balance_violations": t.balance_violations, "fallbacks": t.fallbacks,
               "stops": t.stops, "step_ms_median": 1e3 * t.solve_time_median_s,
               "step_ms_p95": 1e3 * t.solve_time_p95_s}
        if off is not None:
            row.update({f"loss_{k}_kg": x for k, x in loss_split(p, res, off).items()})
            row["end_energy_kg"] = end_energy_kg(p, res, off)
            row["pct_of_offline_end"] = 100.0 * (t.h2_kg + row["end_energy_kg"]) / off_kg
        rows.append(row)
        if progress:
            print(row, flush=True)
    return rows


def _run_wind_star(args):
    return run_wind(*args)


def run(names=None, max_solves: int = 12, methods=None, progress=True, on_wind=None,
        processes: int = 1, resume=None, cache_dir: str | None = CACHE_DIR):
    """Rows of every suite wind (or those named, run in the order named), reported in the
    suite's order; ``processes`` winds at a time (separate processes), ``on_wind(rows)`` after
    each wind; ``resume``: rows already measured (their winds are not run again)."""
    winds = suite_winds()
    order = {w["name"]: i for i, w in enumerate(winds)}
    if names:
        unknown = sorted(set(names) - set(order))
        if unknown:
            raise SystemExit(f"bench_schedulers: error: unknown winds {unknown}")
        winds = [w for n in names for w in winds if w["name"] == n]   # in the order given
    done = {}
    for r in resume or ():       # rows of winds already run (e.g. an interrupted run's)
        done.setdefault(r["name"], []).append(r)
    winds = [w for w in winds if w["name"] not in done]
    jobs = [(w, max_solves, methods, progress, cache_dir) for w in winds]
    rows = [r for n in sorted(done, key=order.get) for r in done[n]]
    if processes > 1:
        import concurrent.futures as cf

        with cf.ProcessPoolExecutor(max_workers=processes) as ex:
            for fut in cf.as_completed([ex.submit(_run_wind_star, j) for j in jobs]):
                rs = fut.result()
                done[rs[0]["name"]] = rs
                rows = [r for n in sorted(done, key=order.get) for r in done[n]]
                if on_wind is not None:          # e.g. write the results so far
                    on_wind(rows)
        return rows
    for job in jobs:
        rs = run_wind(*job)
        done[rs[0]["name"]] = rs
        rows = [r for n in sorted(done, key=order.get) for r in done[n]]
        if on_wind is not None:
            on_wind(rows)
    return rows


def totals(rows) -> list[dict]:
    """Per method over the winds: mean and min % of the offline optimum, the hydrogen of all
    winds over the optimum's (% of the offline, total), sums of the counts, median of the
    medians and the largest p95 step time."""
    out = []
    for m in sorted({r["method"] for r in rows}):
        rs = [r for r in rows if r["method"] == m]
        pct = np.array([r["pct_of_offline"] for r in rs], dtype=float)
        d = {"method": m, "winds": len(rs),
             "pct_of_offline_mean": float(np.nanmean(pct)) if np.isfinite(pct).any() else None,
             "pct_of_offline_min": float(np.nanmin(pct)) if np.isfinite(pct).any() else None,
             "pct_of_bound_mean": float(np.mean([r["pct_of_bound"] for r in rs]))}
        off = {r["name"]: r["h2_kg"] for r in rows if r["method"] == "offline optimum"}
        both = [r for r in rs if np.isfinite(off.get(r["name"], np.nan))]
        d["pct_of_offline_total"] = (100.0 * sum(r["h2_kg"] for r in both)
                                     / sum(off[r["name"]] for r in both)) if both else None
        pe = np.array([r.get("pct_of_offline_end", np.nan) for r in rs], dtype=float)
        if np.isfinite(pe).any():
            d["pct_of_offline_end_mean"] = float(np.nanmean(pe))
            d["pct_of_offline_end_min"] = float(np.nanmin(pe))
        for k in ("trips", "ramp_violations", "pitch_rate_violations", "balance_violations",
                  "fallbacks"):
            if k in rs[0]:
                d[k] = int(sum(r[k] for r in rs))
        if "step_ms_median" in rs[0]:
            d["step_ms_median"] = float(np.median([r["step_ms_median"] for r in rs]))
            d["step_ms_p95_max"] = float(max(r["step_ms_p95"] for r in rs))
        out.append(d)
    return out


DOCS = os.path.join(os.path.dirname(RESULTS), os.pardir, "docs", "schedulers.md")
START, END = "<!-- results:start -->", "<!-- results:end -->"


def render(json_path: str, md_path: str = DOCS) -> None:
    """Rewrite the results section of the docs page (between its two markers) from the
    results file."""
    with open(json_path) as f:
        data = json.load(f)
    m = data["meta"]
    lines = [START, "", f"Measured {m['date']} on {m['machine']} ({m['cpus']} CPUs, load "
             f"average {', '.join(f'{x:.1f}' for x in m['load_avg'])}), offline optimum with "
             f"{m['max_solves']} NLP solves at most; {len(m['winds'])} winds.", "",
             "| method | winds | % of offline (mean) | (min) | (total kg) | end energy credited "
             "(mean) | (min) | % of bound (mean) | "
             "trips | ramp viol. | pitch-rate viol. | fallbacks | step ms (median) | p95 (max) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def f2(x, fmt="{:.2f}"):
        return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else fmt.format(x)

    for t in data["totals"]:
        lines.append(f"| {t['method']} | {t['winds']} | {f2(t['pct_of_offline_mean'])} | "
                     f"{f2(t['pct_of_offline_min'])} | {f2(t.get('pct_of_offline_total'))} | "
                     f"{f2(t.get('pct_of_offline_end_mean'))} | "
                     f"{f2(t.get('pct_of_offline_end_min'))} | {f2(t['pct_of_bound_mean'])} | "
                     f"{t.get('trips', '')} | {t.get('ramp_violations', '')} | "
                     f"{t.get('pitch_rate_violations', '')} | {t.get('fallbacks', '')} | "
                     f"{f2(t.get('step_ms_median'), '{:.1f}')} | "
                     f"{f2(t.get('step_ms_p95_max'), '{:.1f}')} |")
    lines += ["", f"Goal (issue 21): at least {GOAL_MIN_PCT} % of the offline optimum on every "
              f"wind, at least {GOAL_MEAN_PCT} % on average, zero trips and violations. "
              "Winds below the per-wind goal:", ""]
    for t in data["totals"]:
        if t["method"] == "offline optimum":
            continue
        low = [r["name"] for r in data["rows"] if r["method"] == t["method"]
               and np.isfinite(r["pct_of_offline"]) and r["pct_of_offline"] < GOAL_MIN_PCT]
        lines.append(f"- {t['method']}: {len(low)} of {t['winds']}"
                     + (f" ({', '.join(low)})" if low else ""))
        low_e = [r["name"] for r in data["rows"] if r["method"] == t["method"]
                 and np.isfinite(r.get("pct_of_offline_end", np.nan))
                 and r["pct_of_offline_end"] < GOAL_MIN_PCT]
        lines.append(f"    - with the end energy credited: {len(low_e)} of {t['winds']}"
                     + (f" ({', '.join(low_e)})" if low_e else ""))
    lines += ["", "Per wind (% of the offline optimum; the offline optimum's row: its stops and "
              "NLP solves; loss against it by step class and the end energy, g):", "",
              "| wind | method | kg | % offline | end credited | % bound | stops | trips | "
              "ramp viol. | pitch-rate viol. | fallbacks | off time | reserve | curtailment | "
              "horizon | end energy |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["rows"]:
        g = [f2(1e3 * r[k], "{:.1f}") if k in r else "" for k in
             ("loss_off_time_kg", "loss_reserve_kg", "loss_curtailment_kg", "loss_horizon_kg",
              "end_energy_kg")]
        if r["method"] == "offline optimum":
            stops = f"{r.get('offline_stops', '')} ({r.get('offline_solves', '')} NLPs)"
            if r.get("error"):
                stops = "no usable schedule"
        else:
            stops = str(r.get("stops", ""))
        counts = [str(r.get(k, "")) for k in ("trips", "ramp_violations",
                                               "pitch_rate_violations", "fallbacks")]
        lines.append(f"| {r['name']} | {r['method']} | {f2(r['h2_kg'], '{:.4f}')} | "
                     f"{f2(r['pct_of_offline'])} | {f2(r.get('pct_of_offline_end'))} | "
                     f"{f2(r['pct_of_bound'])} | {stops} | "
                     f"{' | '.join(counts)} | {' | '.join(g)} |")
    lines += ["", END]
    with open(md_path) as f:
        text = f.read()
    a, b = text.index(START), text.index(END) + len(END)
    with open(md_path, "w") as f:
        f.write(text[:a] + "\n".join(lines) + text[b:])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--winds", nargs="*", help="suite wind names (default all)")
    ap.add_argument("--methods", nargs="*", help="schedulers (default all of the table)")
    ap.add_argument("--max-solves", type=int, default=12)
    ap.add_argument("--processes", type=int, default=1,
                    help="winds run at a time, one process each (default 1)")
    ap.add_argument("--resume", action="store_true",
                    help="keep the winds already in the results file, run the others")
    ap.add_argument("--out", default=os.path.join(RESULTS, "schedulers"))
    ap.add_argument("--cache-dir", default=CACHE_DIR,
                    help="offline optima cache (default .cache/offline_optimum)")
    ap.add_argument("--no-cache", action="store_true",
                    help="compute every offline optimum, read and store no cache")
    ap.add_argument("--offline-only", action="store_true",
                    help="only fill the offline optima cache (no scheduler, no results file)")
    ap.add_argument("--render", action="store_true",
                    help="only rewrite docs/schedulers.md's results from the results file")
    a = ap.parse_args(argv)
    if a.render:
        render(a.out + ".json")
        return 0
    cache_dir = None if a.no_cache else a.cache_dir
    if a.offline_only:
        if cache_dir is None:
            raise SystemExit("bench_schedulers: error: --offline-only needs the cache "
                             "(not --no-cache)")
        run(a.winds, a.max_solves, [], processes=a.processes, cache_dir=cache_dir)
        return 0
    def write(rows):
        _write(rows, a.out, a.max_solves)

    resume = None
    if a.resume and os.path.exists(a.out + ".json"):
        with open(a.out + ".json") as f:
            prev = json.load(f)
        if prev["meta"]["max_solves"] != a.max_solves:
            raise SystemExit(f"bench_schedulers: error: {a.out}.json has max_solves "
                             f"{prev['meta']['max_solves']}, not {a.max_solves}")
        resume = prev["rows"]
    rows = run(a.winds, a.max_solves, a.methods, on_wind=write, processes=a.processes,
               resume=resume, cache_dir=cache_dir)
    write(rows)
    print(json.dumps(totals(rows), indent=1))
    return 0


def _write(rows, out: str, max_solves: int) -> None:
    """The results file (JSON and CSV) and the docs page's results section."""
    meta = {"machine": f"{platform.node()} {platform.machine()} {platform.processor()}".strip(),
            "cpus": os.cpu_count(), "load_avg": os.getloadavg(),
            "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "python": sys.version.split()[0], "max_solves": max_solves,
            "winds": sorted({r["name"] for r in rows}),
            "note": "perfect forecast, dt 1 s, paper-1p5mw, the README table's settings; "
                    "step times measured under the load given (not a budget)"}
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out + ".json", "w") as f:
        json.dump({"meta": meta, "totals": totals(rows), "rows": rows}, f, indent=1,
                  default=float)
    import pandas as pd

    pd.DataFrame(rows).to_csv(out + ".csv", index=False)
    if os.path.exists(DOCS):
        render(out + ".json")


if __name__ == "__main__":
    raise SystemExit(main())
