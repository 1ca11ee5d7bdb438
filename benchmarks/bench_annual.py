"""Benchmark: the annual engine against a straightforward per-second loop of the same plant.

Measures, on ``--hours`` hours (default 2) of the Sand Point TMY3 year from ``--start-hour``
(default 27: 9-10 m/s at the hub, the electrolyzer on):

(a) the engine (:func:`swse_opt.annual.run_annual`, greedy, 1-h chunks with a 60-s warm-up)
    serially, wall and CPU time (``time.process_time``) per simulated hour;
(b) the same with ``--jobs 2`` processes (wall);
(c) the peer: ``GreedyScheduler.run`` (the scheduling package's own per-second loop,
    :func:`swse_opt.scheduling.rollout.rollout`) on the same 1-s wind, without the stack's
    temperature, the curtailment bookkeeping or chunks;
(d) the chunk-boundary effect: the hydrogen of the hours as one chunk against 1-h chunks.

The year's time is extrapolated linearly from the per-hour times (a full year is out of reach
of this machine, see ``docs/annual.md``). Writes ``benchmarks/results/annual.json`` with the
machine, the load average before and after, the date and the numbers, and renders them into
the results block of ``docs/annual.md``.

Run: ``nice python benchmarks/bench_annual.py [--hours 2] [--start-hour 27]``.

With ``--convex-year``: the convex scheduler on the Python engine (the compiled kernel covers
greedy only) and greedy beside it on the same ``--hours``, the year extrapolated from the CPU
time per simulated hour against the 20-minute goal (``annual_convex.json``, rendered into
``docs/benchmarks.md``).

With ``--speed``: the compiled engine (:mod:`swse_opt.annual.kernel`) against its peer, the
Python engine (the straightforward per-second loop of the scheduler objects, the reference),
in the same run on whole days of different character (``--days``, default a calm, a gusty
around the minimum load and a windy above rated day of the Sand Point year): hydrogen, starts
and CPU time of each, their ratio, and the Python year extrapolated from its CPU time per day
(a Python year takes hours). With ``--year`` also the whole year with the compiled engine,
``--jobs`` processes (independent chunks), and serially with the state carried across the
chunks: wall and CPU time (this process and its workers), hydrogen and starts of both. Writes
``benchmarks/results/annual_speed.json`` (and ``annual_year.json``) and renders them into
``docs/annual.md``: ``nice python benchmarks/bench_annual.py --speed --year --jobs 2``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import time
from pathlib import Path

import numpy as np


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


#: Days (0-based) of the Sand Point TMY3 year for the engine comparison and their character.
SPEED_DAYS = {23: "calm (1.4 m/s)", 170: "gusty around the minimum load (6.2 m/s)",
              339: "windy above rated (18.7 m/s)"}


def speed(args) -> int:
    """The compiled engine against the Python engine on whole days, and the compiled year."""
    from swse_opt import load_params
    from swse_opt.annual import load_wind_year, run_annual
    from swse_opt.docs import write_results

    load0 = os.getloadavg()
    p = load_params("paper-1p5mw")
    wy = load_wind_year()
    days = [int(d) for d in args.days.split(",")]
    run_annual(p, wy, hours=1, engine="compiled")        # compile / load the kernel's cache
    rows, cpu_py, cpu_c = [], 0.0, 0.0
    for d in days:
        common = dict(scheduler="greedy", days=1, start_hour=24 * d)
        ref, _, c_ref = _timed(lambda c=common: run_annual(p, wy, engine="python", **c))
        fast, _, c_fast = _timed(lambda c=common: run_annual(p, wy, engine="compiled", **c))
        a, b = ref.summary, fast.summary
        dh = np.abs(fast.hourly["h2_kg"].to_numpy() - ref.hourly["h2_kg"].to_numpy())
        rows.append([d, SPEED_DAYS.get(d, ""), float(ref.hourly["v_hub_mps"].mean()),
                     a["h2_kg"], b["h2_kg"],
                     b["h2_kg"] / a["h2_kg"] - 1.0 if a["h2_kg"] > 0 else 0.0,
                     float(dh.max()), a["starts"], b["starts"], c_ref, c_fast, c_ref / c_fast])
        cpu_py += c_ref
        cpu_c += c_fast
        print(rows[-1], flush=True)
    cmd = "python benchmarks/bench_annual.py --speed" + (" --year" if args.year else "")
    n = len(days)
    write_results(
        "annual_speed",
        [("day", ""), ("character", ""), ("mean hub wind (m/s)", ".1f"),
         ("H2 Python (kg)", ".3f"), ("H2 compiled (kg)", ".3f"), ("day difference", "+.2e"),
         ("largest hourly difference (kg)", ".1e"), ("starts Python", ""),
         ("starts compiled", ""), ("CPU Python (s)", ".1f"), ("CPU compiled (s)", ".2f"),
         ("Python / compiled", ".0f")],
        rows, command=cmd, load_start=load0,
        title="One day of the Sand Point TMY3 year (pvlib 703165TY), greedy on paper-1p5mw, "
              "24-h chunk with its 3600-s warm-up: the Python engine (the reference and the "
              "peer) against the compiled engine, in the same run",
        notes=(f"CPU time over the {n} days: Python {cpu_py:.1f} s, compiled {cpu_c:.2f} s "
               f"(ratio {cpu_py / cpu_c:.0f}). A Python year extrapolated from its CPU time "
               f"per day on these days: {cpu_py / n * 365 / 3600:.1f} CPU h (these days are "
               "not a sample of the year: the calm day costs little, the gusty one most); "
               "the compiled engine's own year is measured below. CPU times are "
               "`time.process_time()` of this process on a shared machine (see the load)."))
    if args.year:
        _year(args, p, wy)
    _render()
    return 0


def _year(args, p, wy) -> None:
    from swse_opt.annual import run_annual
    from swse_opt.docs import write_results

    load0 = os.getloadavg()
    rows = []
    c0 = _cpu_children()
    par, w_par, c_par = _timed(lambda: run_annual(p, wy, scheduler="greedy", jobs=args.jobs,
                                                  engine="compiled"))
    c_par += _cpu_children() - c0
    rows.append([f"compiled, {args.jobs} processes, independent 24-h chunks (3600-s warm-up)",
                 w_par, c_par, par.summary["h2_kg"], par.summary["starts"],
                 par.summary["trips"], None])
    print(rows[-1], flush=True)
    ser, w_ser, c_ser = _timed(lambda: run_annual(p, wy, scheduler="greedy", jobs=1,
                                                  engine="compiled", carry_state=True))
    h_par, h_ser = par.summary["h2_kg"], ser.summary["h2_kg"]
    rows.append(["compiled, serial, state carried across the 24-h chunks", w_ser, c_ser, h_ser,
                 ser.summary["starts"], ser.summary["trips"], 0.0])
    rows[0][6] = h_par / h_ser - 1.0
    print(rows[-1], flush=True)
    dT = float((par.hourly["T_stack_C"] - ser.hourly["T_stack_C"]).abs().max())
    d_starts = int(par.summary["starts"]) - int(ser.summary["starts"])
    write_results(
        "annual_year",
        [("run", ""), ("wall (s)", ".0f"), ("CPU (s)", ".0f"), ("H2 (kg)", ".1f"),
         ("starts", ""), ("trips", ""), ("H2 against the carried state", "+.3%")],
        rows, command=f"python benchmarks/bench_annual.py --speed --year --jobs {args.jobs}",
        load_start=load0,
        title=f"A whole greedy year ({par.summary['hours']:.0f} h) of the Sand Point TMY3 year "
              "on paper-1p5mw with the compiled engine",
        notes=(f"CPU: this process and its worker processes (`resource.getrusage`). "
               f"Independent chunks against the carried state: {d_starts:+d} starts, largest "
               "difference of an hour's mean stack "
               f"temperature {dT:.1f} K. Wall time on a shared machine: see the load."))


#: Wall-clock goal of a convex-scheduler year on this 2-core machine (the annual issue), s.
CONVEX_YEAR_GOAL_S = 20 * 60


def convex_year(args) -> int:
    """How far a convex-scheduler year is: the Python engine (the only engine that runs the
    convex scheduler) on ``--hours`` hours from ``--start-hour``, greedy beside it, and the year
    extrapolated from the CPU time per simulated hour, against the per-second budget the
    20-minute goal leaves on two cores."""
    from swse_opt import load_params
    from swse_opt.annual import load_wind_year, run_annual
    from swse_opt.docs import write_results

    load0 = os.getloadavg()
    p = load_params("paper-1p5mw")
    wy = load_wind_year()
    h0, nh = args.start_hour, args.hours
    steps = nh * 3600
    rows = []
    run_annual(p, wy, scheduler="convex", hours=1, start_hour=h0, warmup_s=0)   # warm caches
    for name in ("greedy", "convex"):
        res, wall, cpu = _timed(lambda n=name: run_annual(
            p, wy, scheduler=n, start_hour=h0, hours=nh, chunk_hours=nh, warmup_s=60,
            engine="python"))
        year_cpu = cpu / nh * 8760
        rows.append([f"{name}, Python engine", wall / nh, cpu / nh, 1e3 * cpu / steps,
                     year_cpu / 3600, year_cpu / 2 / 60, res.summary["h2_kg"],
                     res.summary["starts"]])
        print(rows[-1], flush=True)
    budget_us = 1e6 * 2 * CONVEX_YEAR_GOAL_S / (8760 * 3600)
    write_results(
        "annual_convex",
        [("engine and scheduler", ""), ("wall per simulated hour (s)", ".3g"),
         ("CPU per simulated hour (s)", ".3g"), ("CPU per simulated second (ms)", ".3g"),
         ("year, serial CPU (h)", ".3g"), ("year on 2 processes, ideal (min)", ".0f"),
         ("H2 (kg)", ".3f"), ("starts", "")],
        rows, command=f"python benchmarks/bench_annual.py --convex-year --hours {nh} "
                      f"--start-hour {h0}",
        load_start=load0,
        title=f"How far a convex-scheduler year is: {nh} h of the Sand Point TMY3 year from "
              f"hour {h0} on paper-1p5mw, one chunk with a 60-s warm-up",
        notes=(f"The 20-minute goal on 2 cores leaves {budget_us:.0f} us of CPU per simulated "
               "second for the plant, the stack and the scheduler together; the convex "
               "scheduler decides every second (dt = 1 s) and its whole step (forecast check, "
               "lull rule, the banded interior point, stop planning, projection) is Python "
               "around one compiled QP call. The year is extrapolated linearly from these "
               "hours (windy hours cost more than calm ones). CPU: `time.process_time()` on a "
               "shared machine (see the load)."))
    _render()
    return 0


def _render() -> None:
    from swse_opt.docs import render_docs

    render_docs(Path(__file__).parents[1] / "docs")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=int, default=2)
    ap.add_argument("--start-hour", type=int, default=27)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "annual.json"))
    ap.add_argument("--speed", action="store_true",
                    help="the compiled engine against the Python engine (annual_speed.json)")
    ap.add_argument("--days", default=",".join(map(str, SPEED_DAYS)),
                    help="with --speed: days (0-based) of the year to compare on")
    ap.add_argument("--year", action="store_true",
                    help="with --speed: also the whole year with the compiled engine")
    ap.add_argument("--jobs", type=int, default=2, help="with --year: worker processes")
    ap.add_argument("--convex-year", action="store_true",
                    help="how far a convex-scheduler year is (annual_convex.json)")
    args = ap.parse_args(argv)
    if args.speed:
        return speed(args)
    if args.convex_year:
        return convex_year(args)

    from swse_opt import load_params
    from swse_opt.annual import load_wind_year, run_annual, turbulent_seconds
    from swse_opt.scheduling.api import make_scheduler

    load0 = os.getloadavg()
    p = load_params("paper-1p5mw")
    wy = load_wind_year()
    h0, nh = args.start_hour, args.hours
    run = dict(scheduler="greedy", start_hour=h0, hours=nh, chunk_hours=1, warmup_s=60,
               engine="python")
    run_annual(p, wy, hours=1, start_hour=h0, chunk_hours=1, warmup_s=0)   # warm the caches
    serial, w_a, c_a = _timed(lambda: run_annual(p, wy, **run))
    par, w_b, _ = _timed(lambda: run_annual(p, wy, jobs=2, **run))
    same = bool(serial.hourly.equals(par.hourly))
    v = turbulent_seconds(wy.hub_speed(), h0 * 3600, nh * 3600 + 200, 0)
    sched = make_scheduler("greedy", p, 1.0)
    peer, w_c, c_c = _timed(lambda: sched.run(v, t_end=float(nh * 3600), bound=False))
    one = run_annual(p, wy, scheduler="greedy", start_hour=h0, hours=nh, chunk_hours=nh,
                     warmup_s=60, engine="python")
    h2_chunks, h2_one = serial.summary["h2_kg"], one.summary["h2_kg"]
    load1 = os.getloadavg()
    per_h = {"engine_serial_wall_s": w_a / nh, "engine_serial_cpu_s": c_a / nh,
             "engine_jobs2_wall_s": w_b / nh, "peer_wall_s": w_c / nh, "peer_cpu_s": c_c / nh}
    res = {
        "benchmark": "bench_annual.py", "date": datetime.datetime.now(datetime.UTC).isoformat(),
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpus": os.cpu_count(), "python": platform.python_version()},
        "load_average_before": load0, "load_average_after": load1,
        "period": {"wind": wy.source, "start_hour": h0, "hours": nh, "params": p.name,
                   "scheduler": "greedy", "chunk_hours": 1, "warmup_s": 60},
        "per_simulated_hour": per_h,
        "year_extrapolated_h": {k: v * 8760 / 3600 for k, v in per_h.items()},
        "engine_over_peer_cpu": c_a / c_c,
        "serial_equals_parallel": same,
        "h2_kg": {"engine_1h_chunks": h2_chunks, "engine_one_chunk": h2_one,
                  "peer_scheduling_plant": float(peer.totals.h2_kg),
                  "chunking_effect_pct": 100.0 * (h2_chunks / h2_one - 1.0)},
        "note": ("extrapolated linearly from the measured hours; the machine was shared "
                 "(see the load averages): CPU times are the fairer comparison"),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=1))
    print(json.dumps(res, indent=1))
    from swse_opt.annual.report import update_page

    page = Path(__file__).parents[1] / "docs" / "annual.md"
    if page.is_file() and update_page(page, args.out):
        print(f"updated {page}")
    assert np.isfinite(h2_one)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
