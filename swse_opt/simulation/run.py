"""Closed-loop simulation: CasADi integration between supervisory samples.

Structure (chosen by measurement, ``benchmarks/bench_simulation.py``): the reduced closed loop is
one SX ODE; one supervisory sample (default 10 ms) is one call of a CasADi ``integrator`` built
once — by default the fixed-step ``"rk"`` plugin (RK4, 1 ms substeps) expanded to SX, which
agrees with a tight-tolerance ``"cvodes"`` reference to ~1e-6 pu and is several times faster than
calling cvodes per sample; ``method="cvodes"`` is available for verification. The mode logic,
protection and events run in Python at the sample boundaries, so every discontinuity falls on a
sample boundary.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.optimize import root

from ..components.losses import ael_power_from_dfig_pu
from ..errors import SimulationError
from ..params import SystemParams, load_params
from ..steady.operating_point import operating_point, stack_state
from .closed_loop import SUPERVISORY_INPUTS, ClosedLoopModel, build_closed_loop
from .result import SimulationResult
from .scenario import Scenario, load_scenario
from .supervisor import Supervisor, SupervisorInputs

__all__ = ["simulate", "Stepper", "initial_state"]

_INTEGRATED = ("h2", "e_dfig")   # running integrals: not part of the steady state


@dataclass(frozen=True)
class Stepper:
    """One supervisory sample of the closed loop as a compiled CasADi call.

    Attributes
    ----------
    model : ClosedLoopModel
    step : casadi.Function
        ``(x, u) -> (x_next, y_next)`` over ``dt`` seconds.
    outputs : casadi.Function
        ``(x, u) -> y``.
    dt : float
        Sample period (s).
    """

    model: ClosedLoopModel
    step: ca.Function
    outputs: ca.Function
    dt: float

    @classmethod
    def build(cls, model: ClosedLoopModel, dt: float, method: str = "rk", substep: float = 1e-3,
              tol: float = 1e-10) -> Stepper:
        """Build the per-sample integrator.

        Parameters
        ----------
        method : {"rk", "cvodes", "idas"}
            Fixed-step RK4 (``substep`` s) or variable-step BDF with ``tol`` relative and
            absolute tolerance on states scaled by their nominal values.
        """
        comp = model.component
        scale = np.array([model.x_nominal[n] for n in comp.x])
        xs = ca.SX.sym("xs", len(comp.x))
        u = comp.us
        x_phys = xs * scale
        ode = ca.substitute(comp.ode_vec, comp.xs, x_phys) / scale
        dae = {"x": xs, "p": u, "ode": ode}
        if method == "rk":
            n = max(1, int(round(dt / substep)))
            integ = ca.integrator("F", "rk", dae, 0.0, dt,
                                  {"number_of_finite_elements": n, "simplify": True}).expand()
        elif method in ("cvodes", "idas"):
            integ = ca.integrator("F", method, dae, 0.0, dt,
                                  {"abstol": tol, "reltol": tol, "max_num_steps": 100000})
        else:
            raise ValueError(f"method must be 'rk', 'cvodes' or 'idas', got {method!r}")
        xk = ca.MX.sym("x", len(comp.x))
        uk = ca.MX.sym("u", len(comp.u))
        xf = integ(x0=xk / scale, p=uk)["xf"] * scale
        yfun = ca.Function("y", [comp.xs, comp.us], [comp.y_vec])
        step = ca.Function("step", [xk, uk], [xf, yfun(xf, uk)], ["x", "u"], ["x_next", "y"])
        if method == "rk":
            step = step.expand()
        return cls(model=model, step=step, outputs=yfun, dt=dt)


def _inputs_vector(v_wind: float, inp: SupervisorInputs) -> np.ndarray:
    vals = {"v_wind": v_wind, **vars(inp)}
    return np.array([vals[k] for k in SUPERVISORY_INPUTS], dtype=float)


def initial_state(model: ClosedLoopModel, p: SystemParams, v_wind: float, mode: str,
                  overrides: dict | None = None) -> tuple[np.ndarray, SupervisorInputs]:
    """Steady initial state at ``v_wind`` (m/s) in ``mode``.

    The guess comes from :func:`swse_opt.steady.operating_point`; the states not held by
    ``overrides`` (``p_dfig_pu`` and/or ``omega_pu``: then the mechanical and MSC states are
    held and only the electrical ones settle) are found by solving ``ode(x) = 0`` with the exact
    CasADi Jacobian.

    Returns
    -------
    (x0, inputs) : the state vector and the supervisory inputs it is in equilibrium with.
    """
    comp = model.component
    op = operating_point(p, v_wind, mode=mode)
    if not op.exists:
        raise SimulationError(f"no steady initial state at {v_wind:g} m/s in {mode}-mode: "
                              f"{op.reason}", 0.0, {})
    overrides = dict(overrides or {})
    p_dfig = float(overrides.get("p_dfig_pu", op.p_dfig_pu))
    w0 = float(overrides.get("omega_pu", op.omega_pu))
    p_ael = float(ael_power_from_dfig_pu(p_dfig, p.losses)) if op.p_ael_pu > 0 else 0.0
    i_stack, _, _ = stack_state(p, p_ael)
    guess = {"omega": w0, "omega_t": w0, "omega_g": w0, "theta_tw": 0.0, "beta": op.beta_deg,
             "u_dc2": model.x_nominal["u_dc2"] * op.u_ac_pu, "p_dfig": p_dfig, "p_rl": p_dfig,
             "x_pitch": op.beta_deg, "x_v": op.duty, "x_i": 0.0}
    for k in range(p.buck.groups):
        guess[f"i_L{k + 1}"] = i_stack / p.buck.groups
    x0 = np.array([guess.get(n, 0.0) for n in comp.x], dtype=float)
    held = set(_INTEGRATED)
    if overrides:
        held |= {"omega", "omega_t", "omega_g", "theta_tw", "p_dfig", "p_rl", "beta", "x_pitch"}
    free = np.array([i for i, n in enumerate(comp.x) if n not in held])
    inp = SupervisorInputs(mode_e=1.0 if mode == "E" else 0.0,
                           ael_on=1.0 if op.p_ael_pu > 0 else 0.0, p_ael_ref=p_ael)
    u = _inputs_vector(v_wind, inp)
    ode = ca.substitute(comp.ode_vec, comp.us, ca.DM(u))
    f = ca.Function("f", [comp.xs], [ode, ca.jacobian(ode, comp.xs)])
    scale = np.array([model.x_nominal[n] for n in comp.x])

    def fun(z):
        x = x0.copy()
        x[free] = z * scale[free]
        r, J = f(x)
        return (np.asarray(r).ravel()[free],
                np.asarray(J)[np.ix_(free, free)] * scale[free])

    sol = root(fun, x0[free] / scale[free], jac=True, method="hybr", options={"xtol": 1e-14})
    x0[free] = sol.x * scale[free]
    resid = float(np.max(np.abs(fun(sol.x)[0] / scale[free])))
    if not np.isfinite(resid) or resid > 1e-6:
        raise SimulationError(f"initial steady state at {v_wind:g} m/s not found "
                              f"(residual {resid:.3g})", 0.0, {})
    return x0, inp


def _resolve(params, scenario) -> tuple[SystemParams, Scenario]:
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if params is None:
        params = sc.params
    p = params if isinstance(params, SystemParams) else load_params(params)
    return p, sc


def simulate(params, scenario, fidelity: str = "reduced", t_end: float | None = None,
             method: str = "rk", progress: bool = False, stepper: Stepper | None = None
             ) -> SimulationResult:
    """Run a closed-loop simulation.

    Parameters
    ----------
    params : SystemParams, str or None
        Parameter set (object, built-in name or TOML path); None: the scenario's own.
    scenario : Scenario or str
        Scenario object, built-in name (``"case1"`` ... ``"case5"``) or TOML path.
    fidelity : {"reduced"}
        Model fidelity; the full electromagnetic model is a later issue.
    t_end : float, optional
        Run length (s); may exceed the scenario's default when its wind covers it.
    method : {"rk", "cvodes", "idas"}
        Integrator plugin (see module doc).
    progress : bool
        Show a tqdm progress bar.
    stepper : Stepper, optional
        A prebuilt stepper for this parameter set (reuse across runs to skip the build).

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        When the integrator fails; ``exc.partial`` holds the result up to that time.
    """
    if fidelity != "reduced":
        raise ValueError(f"fidelity {fidelity!r} is not available; use 'reduced'")
    p, sc = _resolve(params, scenario)
    t_end = sc.t_end if t_end is None else float(t_end)
    if t_end <= 0:
        raise ValueError(f"t_end must be positive, got {t_end}")
    if not sc.wind.covers(t_end):
        raise ValueError(f"the wind of scenario {sc.name!r} ends at {sc.wind.t_s[-1]:g} s, "
                         f"before t_end = {t_end:g} s")
    dt = p.supervisor.sample
    st = stepper or Stepper.build(build_closed_loop(p), dt, method)
    comp = st.model.component
    n = int(round(t_end / dt))
    t = np.arange(n + 1) * dt
    v = np.asarray(sc.wind.at(t), dtype=float)
    sup = Supervisor(p, sc.ramp_limit, sc.mode_switching)
    op0 = operating_point(p, float(v[0]), mode="auto" if sc.mode_switching else "N")
    x, inp0 = initial_state(st.model, p, float(v[0]), op0.mode, sc.initial)
    X = np.empty((n + 1, len(comp.x)))
    Y = np.empty((n + 1, len(comp.y)))
    modes = np.empty(n + 1, dtype="<U1")
    X[0] = x
    Y[0] = np.asarray(st.outputs(x, _inputs_vector(v[0], inp0))).ravel()
    yname = {k: i for i, k in enumerate(comp.y)}

    def measure(k):
        return {"omega": Y[k, yname["omega_pu"]], "p_dfig_pu": Y[k, yname["p_dfig_pu"]],
                "p_mppt_pu": Y[k, yname["p_mppt_pu"]], "p_ael_pu": Y[k, yname["p_ael_pu"]],
                "u_ac_pu": Y[k, yname["u_ac_pu"]]}

    sup.start(op0.mode, inp0.ael_on > 0, inp0.p_ael_ref, measure(0))
    modes[0] = sup.mode
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, unit="sample", desc=f"simulate {sc.name}", leave=False)
    t0 = time.perf_counter()
    last = n
    error = None
    for k in range(n):
        uk = _inputs_vector(v[k], sup.inputs)
        xn, yn = st.step(x, uk)
        xn = np.asarray(xn).ravel()
        if not np.all(np.isfinite(xn)):
            bad = {comp.x[i]: float(xn[i]) for i in np.flatnonzero(~np.isfinite(xn))}
            error = (t[k + 1], bad)
            last = k
            break
        x = xn
        X[k + 1] = x
        Y[k + 1] = np.asarray(yn).ravel()
        sup.update(t[k + 1], measure(k + 1))
        modes[k + 1] = sup.mode
        if bar is not None and k % 100 == 0:
            bar.update(min(100, n - k))
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    m = last + 1
    signals = {name: X[:m, i] for i, name in enumerate(comp.x)}
    signals.update({name: Y[:m, i] for i, name in enumerate(comp.y)})
    signals["v_wind_mps"] = v[:m]
    units = dict(comp.units)
    units.update({"v_wind_mps": "m/s", "_P_base_W": p.P_base})
    res = SimulationResult(t_s=t[:m], signals=signals, units=units, mode=modes[:m],
                           events=list(sup.events), params_name=p.name, scenario_name=sc.name,
                           success=error is None, wall_time_s=wall,
                           message="" if error is None else f"integrator failed at "
                           f"t = {error[0]:.4f} s")
    if error is not None:
        names = ", ".join(f"{k} = {val}" for k, val in error[1].items())
        raise SimulationError(f"integration failed at t = {error[0]:.4f} s: non-finite states "
                              f"{names}", error[0], error[1], partial=res)
    return res
