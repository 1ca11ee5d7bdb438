"""Benchmark: paper case 5 (30 s) on the full-fidelity electrical model.

Called by ``benchmarks/bench_simulation.py`` (or run alone: ``python benchmarks/bench_full.py``).
In one run, on the same equations, supervisor and sampling:

(a) the default: CasADi ``cvodes`` per 10 ms sample in the ``mapaccum`` sample map, tolerance
    ``swse_opt.simulation.full_run.DEFAULT_TOL`` on scaled states, first step ``DEFAULT_OPTIONS``;
(a1) ``cvodes`` at 1e-6 with its own (tiny) first step; (a2) ``cvodes`` at 1e-8; (a3) CasADi ``collocation`` (Radau IIA, degree 3, fixed 1 ms elements,
    Newton): the implicit fixed-step candidate; (a4) RK4 with 0.1 ms substeps (explicit);
(b) ``cvodes`` at 1e-10: the reference;
(c) ``scipy.integrate.solve_ivp(Radau)`` with the exact CasADi Jacobian, one call per sample
    (``radau_reference.simulate_scipy``, shared with ``bench_simulation.py``).

Prints wall time, real-time factor, ratio (c)/(a) and the largest scaled deviation from (b)
over omega, u_dc2, beta and the bus voltage, and the mode events of each run; writes them to
``benchmarks/results/speed_full.json`` (rendered into ``docs/benchmarks.md`` by
``python -m swse_opt.docs``). ``--reduced`` leaves out the collocation candidate (a3), the
slowest (minutes), and says so in the file.
"""

from __future__ import annotations

import os
import time

import numpy as np
from radau_reference import simulate_scipy  # the benchmarks folder is on sys.path

from swse_opt import load_params
from swse_opt.docs import write_results
from swse_opt.simulation import load_scenario, simulate
from swse_opt.simulation.full_loop import build_full_loop
from swse_opt.simulation.full_run import DEFAULT_OPTIONS, DEFAULT_TOL
from swse_opt.simulation.run import Stepper

CASE = "case5"
COMPARED = ("omega", "u_dc2", "beta", "u_ds")


def _stepper(model, dt, method, **kw):
    t0 = time.perf_counter()
    st = Stepper.build(model, dt, method=method, **kw)
    return st, time.perf_counter() - t0


def _diff(sig, ref, model) -> float:
    return max(float(np.max(np.abs(np.asarray(sig[n]) - np.asarray(ref[n]))))
               / model.x_nominal[n] for n in COMPARED)


def _modes(events):
    return [(round(e.t_s, 3), e.detail.split(":")[0]) for e in events if e.kind == "mode"]


def run_full_benchmark(radau: bool = True, reduced: bool = False,
                       command: str = "python benchmarks/bench_full.py") -> dict:
    """Run the measurements of the module doc, write ``speed_full.json``; returns the wall
    times (s) printed."""
    load0 = os.getloadavg()
    sc = load_scenario(CASE)
    p = load_params(sc.params)
    dt = p.supervisor.sample
    model = build_full_loop(p)
    print(f"\nfull fidelity, {CASE}: {sc.t_end:g} s, {len(model.x)} states")
    first = {"integrator_options": DEFAULT_OPTIONS}
    cands = {"(a) cvodes default": ("cvodes", {"tol": DEFAULT_TOL, **first}),
             "(a1) cvodes 1e-6, default step0": ("cvodes", {"tol": 1e-6}),
             "(a2) cvodes 1e-8": ("cvodes", {"tol": 1e-8, **first}),
             "(a3) collocation 1 ms": ("collocation", {"substep": 1e-3, "tol": 1e-9}),
             "(a4) rk4 0.1 ms": ("rk", {"substep": 1e-4, "cache": False}),
             "(b) cvodes 1e-10 (ref)": ("cvodes", {"tol": 1e-10, **first})}
    if reduced:
        del cands["(a3) collocation 1 ms"]
    res, out, rows = {}, {}, []
    for name, (method, kw) in cands.items():
        try:
            st, t_b = _stepper(model, dt, method, **kw)
            r = simulate(p, sc, fidelity="full", stepper=st)
            res[name] = (r, t_b)
        except Exception as exc:  # noqa: BLE001 - a failing candidate is a measurement
            print(f"  {name:32s}: failed ({str(exc).splitlines()[-1][:90]})")
    ref = res["(b) cvodes 1e-10 (ref)"][0]
    for name, (r, t_b) in res.items():
        d = _diff(r.signals, ref.signals, model)
        out[name] = r.wall_time_s
        rows.append([name, r.wall_time_s, sc.t_end / r.wall_time_s, t_b,
                     None if r is ref else d, _modes(r.events) == _modes(ref.events)])
        print(f"  {name:32s}: {r.wall_time_s:7.3f} s ({sc.t_end / r.wall_time_s:5.1f}x real "
              f"time, build {t_b:.2f} s), max scaled diff {d:.1e}, "
              f"events {'=' if _modes(r.events) == _modes(ref.events) else '!='} ref")
    if radau:
        t, X, modes, ev, wall = simulate_scipy(p, sc, model)
        sig = {n: X[:, i] for i, n in enumerate(model.x)}
        d = _diff(sig, ref.signals, model)
        a = res["(a) cvodes default"][0].wall_time_s
        out["(c) radau"] = wall
        rows.append(["(c) scipy solve_ivp Radau, exact CasADi Jacobian", wall, sc.t_end / wall,
                     None, d, _modes(ev) == _modes(ref.events)])
        print(f"  (c) solve_ivp Radau      : {wall:7.3f} s, max scaled diff {d:.1e}, events "
              f"{'=' if _modes(ev) == _modes(ref.events) else '!='} ref")
        print(f"  ratio (c)/(a)            : {wall / a:7.1f}")
    write_results("speed_full",
                  [("integration", ""), ("wall time (s)", ".3g"), ("x real time", ".3g"),
                   ("stepper build (s)", ".3g"), ("max scaled deviation from (b)", ".1e"),
                   ("mode events as (b)", "")],
                  rows, command=command, load_start=load0,
                  title=f"Full fidelity, paper {CASE} ({sc.t_end:g} s, {len(model.x)} states, "
                        f"{dt * 1e3:g} ms supervisory samples), one run each",
                  reduced=("the collocation candidate (a3) was left out (`--reduced`)"
                           if reduced else ""))
    return out


if __name__ == "__main__":
    import sys

    red = "--reduced" in sys.argv[1:]
    run_full_benchmark(reduced=red,
                       command="python benchmarks/bench_full.py" + (" --reduced" if red else ""))
