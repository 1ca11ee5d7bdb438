"""The reference path both speed benchmarks compare against: ``scipy.integrate.solve_ivp(Radau)``
on the CasADi equations of a closed loop, one call per supervisory sample, with the library's
supervisor in the loop (a mirror of ``swse_opt.simulation.run.simulate``).

Shared by ``bench_simulation.py`` (reduced model) and ``bench_full.py`` (full fidelity), which
import it from here (the benchmarks folder is on ``sys.path`` when either runs as a script).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from swse_opt.simulation import initial_state
from swse_opt.simulation.closed_loop import SUPERVISORY_INPUTS
from swse_opt.simulation.run import scenario_flags
from swse_opt.simulation.supervisor import (
    EXTERNAL,
    FLAG_DEFAULTS,
    MEASURED,
    SUP_STATES,
    decode_events,
    initial_supervisor_state,
    plant_inputs,
    supervisor_function,
)
from swse_opt.steady.operating_point import operating_point

NO_EXT = ca.DM.zeros(len(EXTERNAL))


def _inputs_vector(v_wind, inp) -> np.ndarray:
    vals = {"v_wind": v_wind, **vars(inp)}
    return np.array([vals[k] for k in SUPERVISORY_INPUTS], dtype=float)


def simulate_scipy(p, sc, model, rtol=1e-6, atol=1e-8, exact_jacobian=True, timing=None):
    """Mirror of ``run.simulate`` with one ``solve_ivp(Radau)`` call per supervisory sample.

    Returns (t, X, modes, events, wall_time_s); ``timing`` (a dict), when given, receives
    ``cpu_s``, the CPU time of the sample loop.
    """
    comp = model.component
    scale = np.array([model.x_nominal[n] for n in comp.x])
    xs = ca.SX.sym("xs", len(comp.x))
    ode = ca.substitute(comp.ode_vec, comp.xs, xs * scale) / scale
    f_rhs = ca.Function("rhs", [xs, comp.us], [ode])
    f_jac = ca.Function("rhs_jac", [xs, comp.us], [ca.jacobian(ode, xs)])
    f_y = ca.Function("y", [comp.xs, comp.us], [comp.y_vec])

    dt = p.supervisor.sample
    n = int(round(sc.t_end / dt))
    t = np.arange(n + 1) * dt
    v = np.asarray(sc.wind.at(t), dtype=float)
    sup = supervisor_function(p)       # the same central controller the library runs
    fl = scenario_flags(sc)           # no stop command: the remaining flags at their defaults
    flags = ca.DM([*fl, *FLAG_DEFAULTS[len(fl):]])
    op0 = operating_point(p, float(v[0]), mode="auto" if sc.mode_switching else "N")
    x, inp0 = initial_state(model, p, float(v[0]), op0.mode, sc.initial)
    yname = {k: i for i, k in enumerate(comp.y)}
    y0 = np.asarray(f_y(x, _inputs_vector(v[0], inp0))).ravel()
    s_sup = initial_supervisor_state(p, op0.mode, inp0.ael_on > 0, inp0.p_ael_ref,
                                     {k: y0[yname[k]] for k in MEASURED})
    si = {k: i for i, k in enumerate(SUP_STATES)}
    X = np.empty((n + 1, len(comp.x)))
    S = np.empty((n + 1, len(SUP_STATES)))
    X[0], S[0] = x, s_sup
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(n):
        udm = ca.DM(plant_inputs(v[k], s_sup, float(flags[0])))

        def rhs(_t, z, udm=udm):
            return np.asarray(f_rhs(z, udm)).ravel()

        def jac(_t, z, udm=udm):
            return np.asarray(f_jac(z, udm))

        sol = solve_ivp(rhs, (t[k], t[k + 1]), x / scale, method="Radau", rtol=rtol, atol=atol,
                        jac=jac if exact_jacobian else None, t_eval=None, dense_output=False)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {t[k]:.3f} s: {sol.message}")
        x = sol.y[:, -1] * scale
        X[k + 1] = x
        y = np.asarray(f_y(x, udm)).ravel()
        s_sup = np.asarray(sup(s_sup, [y[yname[m]] for m in MEASURED], t[k + 1], flags,
                               NO_EXT)).ravel()
        S[k + 1] = s_sup
    wall = time.perf_counter() - t0
    if timing is not None:
        timing["cpu_s"] = time.process_time() - c0
    modes = np.where(S[:, si["mode_e"]] > 0.5, "E", "N")
    return t, X, modes, decode_events(t, S), wall
