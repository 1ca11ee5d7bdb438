"""Benchmark: paper case 5 (30 s) on the reduced closed loop.

Measures

(a) ``simulate(None, "case5")`` on the default path: the fixed-step RK4 CasADi sample map as a
    C library from the on-disk cache (:mod:`swse_opt.simulation.compiled_cache`; prebuilt
    stepper), median of 5 runs. Reported separately: the first-run compilation into an empty
    cache folder and the build from the cache a later process pays;
(a') the same sample map uncompiled (``cache=False``, the path without a C compiler);
(b) the same with ``method="cvodes"`` at tolerance 1e-10: the reference trajectory;
(c) ``scipy.integrate.solve_ivp(method="Radau", rtol=1e-6, atol=1e-8)`` on the same equations
    (states scaled by ``x_nominal``, exact CasADi Jacobian), one call per supervisory sample,
    with the same Supervisor in the loop (``radau_reference.simulate_scipy``, shared with
    ``bench_full.py``).

Prints wall times, the ratio (c)/(a) of wall times and, as a check against the load of a shared
machine, of CPU times (``time.process_time`` over the same span: the sample loop), the maximum
pu trajectory difference of (a) and (c) against (b) over omega, p_dfig, u_dc2 and beta, and the
mode-change events of every run.

Run: ``python benchmarks/bench_simulation.py`` (then the full-fidelity benchmark of
``bench_full.py`` in the same run); ``--reduced-only`` skips the full-fidelity part,
``--reduced`` shortens it (see ``bench_full.py``). Writes ``benchmarks/results/speed_reduced.json``
(and ``speed_full.json``), rendered into ``docs/benchmarks.md`` by ``python -m swse_opt.docs``.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time

import numpy as np
from bench_full import run_full_benchmark  # the full-fidelity model, same run
from radau_reference import simulate_scipy

from swse_opt import load_params
from swse_opt.docs import write_results
from swse_opt.simulation import (
    Stepper,
    build_closed_loop,
    compiled_cache,
    initial_state,
    load_scenario,
    simulate,
)
from swse_opt.simulation.run import Trajectory, scenario_flags
from swse_opt.steady.operating_point import operating_point

CASE = "case5"
N_RUNS = 11
COMPARED = ("omega", "p_dfig", "u_dc2", "beta")
TARGET_RK_S = 0.5
TARGET_RATIO = 100.0
TARGET_DIFF = 1e-4


def cpu_seconds(st, sc, chunk: int = 500) -> float:
    """CPU time (s) of ``simulate``'s sample loop with stepper ``st`` on scenario ``sc``: the
    span of ``SimulationResult.wall_time_s``, the same calls (a mirror of ``run.simulate``)."""
    p = st.model.params
    dt = p.supervisor.sample
    n = int(round(sc.t_end / dt))
    t = np.arange(n + 1) * dt
    v = np.asarray(sc.wind.at(t), dtype=float)
    op0 = operating_point(p, float(v[0]), mode="auto" if sc.mode_switching else "N",
                          envelope=False)
    x, inp0 = initial_state(st.model, p, float(v[0]), op0.mode, sc.initial)
    tr = Trajectory.start(st, t, v, x, inp0, op0.mode)
    flags = scenario_flags(sc)
    c0 = time.process_time()
    while tr.k < n:
        if not tr.advance(min(chunk, n - tr.k), flags):
            raise RuntimeError("the run failed")
    return time.process_time() - c0


def _max_diff_pu(signals, ref_signals, model) -> tuple[float, str]:
    worst, where = 0.0, ""
    for name in COMPARED:
        d = float(np.max(np.abs(np.asarray(signals[name]) - np.asarray(ref_signals[name]))))
        d /= model.x_nominal[name]
        if d > worst:
            worst, where = d, name
    return worst, where


def _mode_events(events):
    return [(round(e.t_s, 6), e.detail.split(":")[0]) for e in events if e.kind == "mode"]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    load0 = os.getloadavg()
    sc = load_scenario(CASE)
    p = load_params(sc.params)
    dt = p.supervisor.sample
    print(f"{CASE}: {sc.t_end:g} s on {p.name!r}, supervisory sample {dt * 1e3:g} ms, "
          f"{int(round(sc.t_end / dt))} samples; load average {os.getloadavg()[0]:.1f}")

    # (a) default fixed-step RK4
    t0 = time.perf_counter()
    model = build_closed_loop(p)
    t_model = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as cache:     # first run: an empty cache folder
        os.environ[compiled_cache.ENV] = cache
        compiled_cache.forget_loaded()
        t0 = time.perf_counter()
        st_first = Stepper.build(model, dt, method="rk")
        t_build_first = time.perf_counter() - t0
        compiled_cache.forget_loaded()                  # as a new process would
        t0 = time.perf_counter()
        st_rk = Stepper.build(model, dt, method="rk")
        t_build_rk = time.perf_counter() - t0
        how = f"{st_first.compiled} -> {st_rk.compiled}"
    runs = [simulate(None, CASE, method="rk", stepper=st_rk) for _ in range(N_RUNS)]
    wall_rk = statistics.median(r.wall_time_s for r in runs)
    cpu_rk = statistics.median(cpu_seconds(st_rk, sc) for _ in range(N_RUNS))
    res_rk = runs[-1]

    # (a') the same sample map uncompiled
    t0 = time.perf_counter()
    st_unc = Stepper.build(model, dt, method="rk", cache=False)
    t_build_unc = time.perf_counter() - t0
    runs_unc = [simulate(None, CASE, stepper=st_unc) for _ in range(N_RUNS)]
    wall_unc = statistics.median(r.wall_time_s for r in runs_unc)
    d_unc = max(float(np.max(np.abs(runs_unc[-1].signals[k] - res_rk.signals[k])))
                for k in COMPARED)

    # (b) cvodes reference
    t0 = time.perf_counter()
    st_cv = Stepper.build(model, dt, method="cvodes", tol=1e-10)
    t_build_cv = time.perf_counter() - t0
    res_cv = simulate(None, CASE, method="cvodes", stepper=st_cv)
    wall_cv = res_cv.wall_time_s

    # (c) scipy Radau, same equations and supervisory loop
    timing = {}
    t_sp, X_sp, modes_sp, ev_sp, wall_sp = simulate_scipy(p, sc, model, timing=timing)
    cpu_sp = timing["cpu_s"]
    sig_sp = {n: X_sp[:, i] for i, n in enumerate(model.component.x)}
    # for information only: the same without the exact Jacobian (finite differences in scipy)
    _, X_fd, _, ev_fd, wall_fd = simulate_scipy(p, sc, model, exact_jacobian=False)
    sig_fd = {n: X_fd[:, i] for i, n in enumerate(model.component.x)}

    d_rk, w_rk = _max_diff_pu(res_rk.signals, res_cv.signals, model)
    d_sp, w_sp = _max_diff_pu(sig_sp, res_cv.signals, model)
    d_fd, _ = _max_diff_pu(sig_fd, res_cv.signals, model)
    ratio = wall_sp / wall_rk

    print()
    print(f"model build                        : {t_model:8.3f} s")
    print(f"stepper build, first run (compile) : {t_build_first:8.3f} s  ({how})")
    print(f"stepper build  rk (from the cache) : {t_build_rk:8.3f} s; uncompiled {t_build_unc:.3f} s;"
          f" cvodes {t_build_cv:.3f} s")
    print(f"(a) rk4, default (compiled, cached): {wall_rk:8.3f} s   "
          f"(median of {N_RUNS}; runs: {', '.join(f'{r.wall_time_s:.3f}' for r in runs)})")
    print(f"(a') rk4, uncompiled (cache=False) : {wall_unc:8.3f} s   (ratio to Radau "
          f"{wall_sp / wall_unc:.0f}, max |a' - a| {d_unc:.1e})")
    print(f"(b) cvodes tol 1e-10 (reference)   : {wall_cv:8.3f} s")
    print(f"(c) scipy solve_ivp Radau          : {wall_sp:8.3f} s")
    print(f"ratio (c)/(a)                      : {ratio:8.1f}")
    print(f"  CPU time (process_time): (a) {cpu_rk:.3f} s (median of {N_RUNS}), (c) {cpu_sp:.3f} s"
          f", ratio {cpu_sp / cpu_rk:.1f}; load average {os.getloadavg()[0]:.1f}")
    print(f"  info: Radau with finite-difference Jacobian: {wall_fd:.3f} s "
          f"(ratio {wall_fd / wall_rk:.1f}, max diff {d_fd:.2e}, "
          f"mode events agree: {_mode_events(ev_fd) == _mode_events(res_cv.events)})")
    print(f"max |(a) - (b)| pu                 : {d_rk:8.2e}  (worst: {w_rk})")
    print(f"max |(c) - (b)| pu                 : {d_sp:8.2e}  (worst: {w_sp})")

    ev = {"(a) rk": _mode_events(res_rk.events), "(b) cvodes": _mode_events(res_cv.events),
          "(c) radau": _mode_events(ev_sp)}
    print()
    print("mode-change events (t_s, change):")
    for k, e in ev.items():
        print(f"  {k:11s}: {e}")
    agree = ev["(a) rk"] == ev["(b) cvodes"] == ev["(c) radau"]
    modes_agree = bool(np.all(res_rk.mode == res_cv.mode) and np.all(modes_sp == res_cv.mode))
    print(f"  events agree: {agree}; per-sample modes agree: {modes_agree}")

    checks = {f"(a) <= {TARGET_RK_S} s": wall_rk <= TARGET_RK_S,
              f"ratio >= {TARGET_RATIO:g}": ratio >= TARGET_RATIO,
              f"max diff (a) <= {TARGET_DIFF:g}": d_rk <= TARGET_DIFF,
              f"max diff (c) <= {TARGET_DIFF:g}": d_sp <= TARGET_DIFF,
              "mode events agree": agree}
    print()
    for k, ok in checks.items():
        print(f"  [{'PASS' if ok else 'MISS'}] {k}")
    rows = [["(a) default: RK4 1 ms sample map, compiled C from the on-disk cache", wall_rk,
             cpu_rk, d_rk, ev["(a) rk"] == ev["(b) cvodes"]],
            ["(a') the same sample map uncompiled (cache=False)", wall_unc, None, d_unc,
             None],
            ["(b) CasADi cvodes, tol 1e-10 (the reference)", wall_cv, None, None, True],
            ["(c) scipy solve_ivp Radau, exact CasADi Jacobian", wall_sp, cpu_sp, d_sp,
             ev["(c) radau"] == ev["(b) cvodes"]],
            ["(c') scipy solve_ivp Radau, finite-difference Jacobian", wall_fd, None, d_fd,
             _mode_events(ev_fd) == ev["(b) cvodes"]]]
    write_results("speed_reduced",
                  [("integration", ""), ("wall time (s)", ".3g"), ("CPU time (s)", ".3g"),
                   ("max deviation from (b) (pu)", ".1e"), ("mode events as (b)", "")],
                  rows, command="python benchmarks/bench_simulation.py" + (
                      " --reduced-only" if "--reduced-only" in argv else ""),
                  load_start=load0,
                  title=f"Reduced model, paper {CASE} ({sc.t_end:g} s, "
                        f"{int(round(sc.t_end / dt))} samples of {dt * 1e3:g} ms); (a) and (a') "
                        f"median of {N_RUNS} runs, the others one run",
                  notes=(f"Ratio (c)/(a): {ratio:.0f}x in wall time, "
                         f"{cpu_sp / cpu_rk:.0f}x in CPU time; (a') is {wall_sp / wall_unc:.0f}x "
                         f"faster than (c). Stepper build: first run (compilation) "
                         f"{t_build_first:.1f} s, from the cache {t_build_rk:.2f} s, "
                         f"uncompiled {t_build_unc:.2f} s."))
    if "--reduced-only" in argv:
        return 0
    red = "--reduced" in argv
    run_full_benchmark(reduced=red,
                       command="python benchmarks/bench_simulation.py" + (
                           " --reduced" if red else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
