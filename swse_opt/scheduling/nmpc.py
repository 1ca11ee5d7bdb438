"""Economic NMPC scheduler: CasADi multiple shooting on the rotor, the kinetic energy as buffer.

Model on the scheduler step ``dt`` (stage ``k``, wind ``v_k`` held, the plant of
:mod:`.plant`): state ``x_k = (K_k, p_{k-1})``, input ``u_k = (r_k / delta, beta_k / 10 deg)``::

    p_k     = p_{k-1} + dt r_k,              |r_k| <= delta          (eq. 14, both directions)
    K_{k+1} = RK4 of  dK/dt = M omega domega/dt = p_aero(omega, v_k, beta_k) - f omega^2 - d(p_k)

with ``K = 1/2 M omega^2`` (pu s), ``d = dfig_power_for_ael_pu`` (the DFIG power is drawn from
the rotor: the kinetic energy is the only buffer) and ``p_k`` held over step ``k`` exactly as
:class:`.plant.SchedulingPlant` holds it. The speed enters as ``K``, not ``omega``: the same model
after a change of variables whose Lagrangian Hessian is much closer to convex (the aerodynamic
power is concave in ``K``), which the SQP path needs.

Constraints: ``K(omega_B) <= K <= K(omega_C)``, ``P_min <= p <= P_max``, ``0 <= beta <= pitch_max``.
The electrolyzer stays **on over the whole horizon**: the on/off decision is a rule in
:meth:`NMPCScheduler._solve` (start when the horizon is feasible from the start-up allowance
without slack, stop when it is not and the shut-down allowance permits; see there).

Objective (minimised, normalised by ``h_ref`` = hydrogen rate at ``P_max``):
``sum_k dt (-h(p_k)/h_ref + w_beta (beta_k/10)^2 + w_r (r_k/delta)^2)`` with ``h`` the smooth
Faraday-efficiency-aware hydrogen rate (:func:`hydrogen_rate_function`).

Terminal condition (a hard constraint, not a cost): with the wind held at the last forecast
``v_N`` the rotor must end at least at the kinetic energy of the steady MPPT speed
``omega*(v_N)`` **plus** the energy needed to ramp ``p`` down at ``delta`` to what that wind
sustains: ``K_N >= K(omega*) + q (d(p_s + q) - d(p_s)) / (2 delta)``, ``q = max(p_{N-1} - p_s, 0)``,
``p_s`` = MPPT power at ``v_N`` less losses clipped to ``[P_min, P_max]``. Without the reserve the
horizon end may leave ``p`` too high to ramp down before the rotor stalls.

``soft=True`` (default) turns the speed floor and the terminal condition into exact L1 penalties
(slack ``s_k``, ``sigma``; weight ``slack_penalty``) so a wind collapse gives status ``"soft"``
instead of an infeasible NLP; ``soft=False`` keeps them hard (the form the do-mpc benchmark
reproduces). The NLP is built once; each step only passes parameters ``(K_0, p_prev, v_0..N-1)``
and bounds, warm-started with the shifted previous primal-dual solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..components import turbine as wt
from ..components.electrolyzer import current_for_power_paper, faraday_efficiency, h2_rate_kg_s
from ..components.losses import ael_power_from_dfig_pu, dfig_power_for_ael_pu
from ..errors import SchedulerError
from ..params import SystemParams
from .base import PlantState, Scheduler, Setpoint
from .plant import kinetic_energy_pu_s, rotor_constants, rotor_dynamics
from .problem import Limits, availability_table, h2_rate_kg_s_of_pu

__all__ = ["BETA_SCALE_DEG", "NMPCModel", "NMPCSolution", "NMPCScheduler",
           "hydrogen_rate_function", "nmpc_model", "solver_options"]

BETA_SCALE_DEG = 10.0
"""Pitch input scaling (deg per unit of the NLP variable)."""


def hydrogen_rate_function(params: SystemParams) -> ca.Function:
    """Smooth hydrogen rate ``h(p)`` (kg/s) of the electrolyzer power ``p`` (pu), Faraday included.

    ``"paper"`` U-I model: closed form (current of ``E_rev + R_int i`` at the power, Ulleberg
    Faraday efficiency at its density); ``"ulleberg"``: cubic B-spline through
    :func:`.problem.h2_rate_kg_s_of_pu` on 201 points of ``[0, 1.05 P_rated]``.

    Returns
    -------
    casadi.Function
        ``h2(p_ael_pu) -> mdot_kg_s``.
    """
    e = params.electrolyzer
    p = ca.SX.sym("p_ael_pu")
    if e.model == "paper":
        i = current_for_power_paper(p * params.P_base, e.E_rev, e.R_int)
        m = h2_rate_kg_s(i, e.n_cells, faraday_efficiency(i / e.A_cell, e.ulleberg))
    else:
        grid = np.linspace(0.0, 1.05 * e.P_rated / params.P_base, 201)
        spl = ca.interpolant("h2_table", "bspline", [grid], h2_rate_kg_s_of_pu(params, grid))
        m = spl(p)
    return ca.Function("h2", [p], [m], ["p_ael_pu"], ["mdot_kg_s"])


@dataclass(frozen=True)
class NMPCModel:
    """The discrete-time NMPC model as CasADi Functions (reused by the do-mpc benchmark).

    Attributes
    ----------
    step : casadi.Function
        ``step(x, u, v) -> x_next``, ``x = (K pu s, p_prev pu)``, ``u = (r/delta, beta/10 deg)``.
    stage : casadi.Function
        ``stage(x, u) -> l`` (normalised hydrogen s; negative hydrogen plus penalties).
    terminal : casadi.Function
        ``terminal(x_N, v_N) -> margin`` (pu s), feasible when ``>= 0``.
    h2 : casadi.Function
        ``h2(p) -> kg/s``.
    h_ref_kg_s, ramp_pu_s, dt_s : float
    K_min, K_max : float
        Kinetic energy at ``omega_B``, ``omega_C`` (pu s).
    u_lb, u_ub : numpy.ndarray
        Input bounds (scaled).
    """

    step: ca.Function
    stage: ca.Function
    terminal: ca.Function
    h2: ca.Function
    h_ref_kg_s: float
    ramp_pu_s: float
    dt_s: float
    K_min: float
    K_max: float
    u_lb: np.ndarray
    u_ub: np.ndarray


def nmpc_model(params: SystemParams, limits: Limits, n_sub: int = 1, pitch_weight: float = 1e-3,
               rate_weight: float = 1e-4, pitch_model: str = "shed") -> NMPCModel:
    """Build :class:`NMPCModel` for a parameter set on ``limits.dt_s`` (see the module notes).

    Parameters
    ----------
    params : SystemParams
    limits : Limits
        Step, ramp and range of the electrolyzer (:func:`.problem.limits_from_params`).
    n_sub : int
        RK4 substeps per step.
    pitch_weight, rate_weight : float
        Weights of ``(beta/10 deg)^2`` and ``(r/delta)^2`` per second (normalised hydrogen).
    """
    c = rotor_constants(params)
    dt, delta, loss = limits.dt_s, limits.ramp_pu_s, params.losses
    rotor, h2 = rotor_dynamics(params), hydrogen_rate_function(params)
    h_ref = float(h2(limits.p_max_pu))
    x, u, v = ca.SX.sym("x", 2), ca.SX.sym("u", 2), ca.SX.sym("v")
    p_k = x[1] + dt * delta * u[0]
    d = dfig_power_for_ael_pu(p_k, loss)
    if pitch_model == "beta":
        beta, load = BETA_SCALE_DEG * u[1], d
    else:
        beta, load = 0.0, d + u[1]

    def dK(K):
        w = ca.sqrt(2.0 * K / c.M_s)
        return c.M_s * w * rotor(w, v, beta, load)

    K, h = x[0], dt / n_sub
    for _ in range(n_sub):
        k1 = dK(K)
        k2 = dK(K + 0.5 * h * k1)
        k3 = dK(K + 0.5 * h * k2)
        K = K + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + dK(K + h * k3))
    step = ca.Function("step", [x, u, v], [ca.vertcat(K, p_k)], ["x", "u", "v"], ["x_next"])
    cost = dt * (-h2(p_k) / h_ref + pitch_weight * u[1] ** 2 + rate_weight * u[0] ** 2)
    stage = ca.Function("stage", [x, u], [cost], ["x", "u"], ["l"])
    lam_opt, _ = wt.cp_optimum(params.turbine.cp)
    w_s = ca.fmin(ca.fmax(lam_opt * v / c.lam_per_omega_v, c.omega_min), c.omega_max)
    a_s = wt.aero_power(w_s, v, 0.0, params) / params.P_base - c.f_pu * w_s ** 2
    p_s = ca.fmin(ca.fmax(ael_power_from_dfig_pu(a_s, loss), limits.p_min_pu), limits.p_max_pu)
    q = ca.fmax(x[1] - p_s, 0.0)
    reserve = q * (dfig_power_for_ael_pu(p_s + q, loss) - dfig_power_for_ael_pu(p_s, loss))
    margin = x[0] - 0.5 * c.M_s * w_s ** 2 - reserve / (2.0 * delta)
    terminal = ca.Function("terminal", [x, v], [margin], ["x", "v"], ["margin"])
    t = params.turbine
    return NMPCModel(step, stage, terminal, h2, h_ref, delta, dt,
                     float(kinetic_energy_pu_s(params, c.omega_min)),
                     float(kinetic_energy_pu_s(params, c.omega_max)),
                     np.array([-1.0, max(t.pitch_min, 0.0) / BETA_SCALE_DEG if pitch_model == "beta" else 0.0]),
                     np.array([1.0, t.pitch_max / BETA_SCALE_DEG if pitch_model == "beta" else 2.0]))


def solver_options(solver: str, tol: float, max_iter: int, warm: bool = True) -> dict:
    """Default ``nlpsol`` options: quiet, tolerance ``tol``; IPOPT warm-start options if ``warm``.

    ``"sqpmethod"`` uses ``qrqp`` and ``convexify_strategy="eigen-clip"`` (the economic Hessian
    is indefinite away from the optimum); ``"ipopt"`` with ``warm`` sets
    ``warm_start_init_point`` with small ``mu_init`` and bound pushes, which is what makes its
    warm start useful at all.
    """
    if solver == "sqpmethod":
        return {"qpsol": "qrqp", "convexify_strategy": "eigen-clip", "tol_pr": tol,
                "tol_du": tol, "max_iter": max_iter, "error_on_fail": False,
                "print_header": False, "print_iteration": False, "print_status": False,
                "print_time": False,
                "qpsol_options": {"print_iter": False, "print_header": False,
                                  "print_info": False, "error_on_fail": False}}
    if solver == "ipopt":
        o = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
             "ipopt.tol": tol, "ipopt.max_iter": max_iter, "error_on_fail": False}
        if warm:
            o.update({"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
                      "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                      "ipopt.warm_start_slack_bound_push": 1e-9})
        return o
    raise SchedulerError(f"solver = {solver!r} is not one of 'sqpmethod', 'ipopt'")


@dataclass(frozen=True)
class NMPCSolution:
    """One horizon solve.

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"soft"`` (a slack > 1e-7 pu s) or ``"failed"``.
    return_status : str
        The solver's own status text.
    objective : float
        NLP objective (normalised hydrogen s, penalties included).
    h2_kg : float
        Planned hydrogen over the horizon (kg).
    p_ael_pu, rate_pu_s, beta_deg : numpy.ndarray
        Planned power per step (pu), its rate (pu/s) and pitch (deg), length N.
    omega_pu : numpy.ndarray
        Predicted speed at the step boundaries (pu), length N + 1.
    slack_pu_s : float
        Largest slack (0 for ``soft=False``).
    iterations : int
    """

    status: str
    return_status: str
    objective: float
    h2_kg: float
    p_ael_pu: np.ndarray
    rate_pu_s: np.ndarray
    beta_deg: np.ndarray
    omega_pu: np.ndarray
    slack_pu_s: float
    iterations: int


class NMPCScheduler(Scheduler):
    """Economic NMPC on the rotor model (module notes), CasADi ``nlpsol`` built once.

    Options (besides the base ones): ``solver`` (``"sqpmethod"`` with qrqp, or ``"ipopt"``),
    ``soft`` (bool), ``slack_penalty`` (normalised hydrogen per pu s), ``pitch_weight``,
    ``rate_weight``, ``n_sub`` (RK4 substeps), ``tol``, ``max_iter`` and ``solver_options``
    (dict merged over :func:`solver_options`). Default horizon 10 s.
    """

    name = "nmpc"
    _options = {"solver": "sqpmethod", "soft": True, "slack_penalty": 100.0,
                "pitch_weight": 1e-3, "rate_weight": 1e-4, "n_sub": 1, "tol": 1e-8,
                "max_iter": 100, "solver_options": None, "pitch_model": "shed"}

    def _default_horizon_steps(self, params: SystemParams, dt_s: float) -> int:
        return max(1, round(10.0 / dt_s))

    def _setup(self) -> None:
        o, N, lim = self.options, self.n_horizon, self.limits
        if o["solver"] not in ("sqpmethod", "ipopt"):
            raise SchedulerError(f"solver = {o['solver']!r} is not one of 'sqpmethod', 'ipopt'")
        m = self.model = nmpc_model(self.params, lim, int(o["n_sub"]), float(o["pitch_weight"]),
                                    float(o["rate_weight"]), o["pitch_model"])
        soft, W = bool(o["soft"]), float(o["slack_penalty"])
        self._nb, self._ng = (5, 3) if soft else (4, 2)   # variables / constraints per stage
        P = ca.SX.sym("P", 2 + N)                          # K_0, p_prev, v_0 .. v_{N-1}
        xk, w, g, J = P[0:2], [], [], 0
        for k in range(N):
            uk, xn = ca.SX.sym(f"u{k}", 2), ca.SX.sym(f"x{k + 1}", 2)
            J += m.stage(xk, uk)
            g.append(xn - m.step(xk, uk, P[2 + k]))
            if soft:
                sk = ca.SX.sym(f"s{k}")
                w += [uk, sk, xn]
                g.append(xn[0] + sk)                       # >= K_min (soft speed floor)
                J += W * lim.dt_s * sk
            else:
                w += [uk, xn]
            xk = xn
        term = m.terminal(xk, P[1 + N])
        if soft:
            sig = ca.SX.sym("sigma")
            w.append(sig)
            term, J = term + sig, J + W * sig
        g.append(term)
        nlp = {"x": ca.vertcat(*w), "p": P, "f": J, "g": ca.vertcat(*g)}
        opts = dict(o["solver_options"] or {})
        self._solver = ca.nlpsol("nmpc", o["solver"], nlp,
                                 {**solver_options(o["solver"], o["tol"], o["max_iter"]), **opts})
        self._solver_cold = self._solver if o["solver"] == "sqpmethod" else ca.nlpsol(
            "nmpc_cold", "ipopt", nlp,
            {**solver_options("ipopt", o["tol"], o["max_iter"], warm=False), **opts})
        K_floor = float(kinetic_energy_pu_s(self.params, 0.5 * rotor_constants(self.params).omega_min))
        blk_lb = np.r_[m.u_lb, [0.0] if soft else [], K_floor if soft else m.K_min, lim.p_min_pu]
        blk_ub = np.r_[m.u_ub, [np.inf] if soft else [], m.K_max, lim.p_max_pu]
        tail = [0.0] if soft else []
        lbx = np.r_[np.tile(blk_lb, N), tail]
        ubx = np.r_[np.tile(blk_ub, N), [np.inf] if soft else []]
        lbx_start, ubx_start = lbx.copy(), ubx.copy()
        lbx_start[0], ubx_start[0] = -np.inf, np.inf       # jump 0 -> [P_min, SU] at start-up
        ubx_start[self._nb - 1] = min(lim.startup_pu, lim.p_max_pu)
        g_lb = np.r_[0.0, 0.0, m.K_min] if soft else np.zeros(2)
        g_ub = np.r_[0.0, 0.0, np.inf] if soft else np.zeros(2)
        self._bounds = {key: {"lbx": ca.DM(lx), "ubx": ca.DM(ux),
                              "lbg": ca.DM(np.r_[np.tile(g_lb, N), 0.0]),
                              "ubg": ca.DM(np.r_[np.tile(g_ub, N), np.inf])}
                        for key, lx, ux in (("on", lbx, ubx), ("start", lbx_start, ubx_start))}
        self._table = availability_table(self.params)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start."""
        self._warm = None

    # ------------------------------------------------------------------ horizon solve
    def _call_solver(self, args: dict, warm: bool) -> dict:
        """Call the NLP solver (a seam for tests); returns the solver's output dict."""
        return (self._solver if warm else self._solver_cold).call(args)

    def _initial_guess(self, K0: float, p_prev: float, fc: np.ndarray, start: bool) -> np.ndarray:
        """Roll the model out with ``p`` ramping towards the sustainable power, fine pitch."""
        m, lim, nb = self.model, self.limits, self._nb
        x = np.zeros(self.n_horizon * nb + (1 if nb == 5 else 0))
        xk = np.array([K0, p_prev])
        target = np.clip(self._table.p_avail(fc), lim.p_min_pu, lim.p_max_pu)
        for k in range(self.n_horizon):
            lo = lim.p_min_pu if start and k == 0 else xk[1] - m.ramp_pu_s * m.dt_s
            hi = (lim.startup_pu if start and k == 0 else xk[1] + m.ramp_pu_s * m.dt_s)
            pk = float(np.clip(target[k], max(lo, lim.p_min_pu), max(min(hi, lim.p_max_pu), lo)))
            uk = np.array([(pk - xk[1]) / (m.ramp_pu_s * m.dt_s), 0.0])
            xn = np.array(m.step(xk, uk, fc[k])).ravel()
            xn[0] = min(max(xn[0], 0.6 * m.K_min), m.K_max)
            x[k * nb:(k + 1) * nb] = np.r_[uk, [0.0] if nb == 5 else [], xn]
            xk = xn
        return x

    def _shifted(self) -> dict:
        x, lx, lg = self._warm
        nb, ng, n = self._nb, self._ng, self.n_horizon * self._nb
        return {"x0": np.r_[x[nb:n], x[n - nb:n], x[n:]],
                "lam_x0": np.r_[lx[nb:n], lx[n - nb:n], lx[n:]],
                "lam_g0": np.r_[lg[ng:-1], lg[-1 - ng:-1], lg[-1:]]}

    def solve_horizon(self, state: PlantState, forecast, start: bool = False) -> NMPCSolution:
        """Solve the horizon NLP from ``state`` with the wind ``forecast`` (m/s).

        Parameters
        ----------
        state : PlantState
            Measured speed (pu) and the electrolyzer power of the last step (pu).
        forecast : array_like
            ``n_horizon`` wind speeds (m/s).
        start : bool
            Plan a start-up: ``p_prev = 0`` and the first power in ``[P_min, SU]``.

        Returns
        -------
        NMPCSolution
        """
        fc = np.asarray(forecast, dtype=float)[: self.n_horizon]
        K0 = float(kinetic_energy_pu_s(self.params, state.omega_pu))
        p_prev = 0.0 if start else float(state.p_ael_pu)
        args = dict(self._bounds["start" if start else "on"])
        args["p"] = ca.DM(np.r_[K0, p_prev, fc])
        warm = self._warm is not None and not start
        if warm:
            args.update({k: ca.DM(v) for k, v in self._shifted().items()})
        else:
            args["x0"] = ca.DM(self._initial_guess(K0, p_prev, fc, start))
        out = self._call_solver(args, warm)
        st = (self._solver if warm else self._solver_cold).stats()
        x = np.asarray(out["x"]).ravel()
        ok = bool(st.get("success", False)) and np.all(np.isfinite(x))
        self._warm = (x, np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel()) \
            if ok else None
        return self._unpack(x, float(out["f"]), K0, ok, st)

    def _unpack(self, x, f, K0, ok, st) -> NMPCSolution:
        m, nb, N = self.model, self._nb, self.n_horizon
        blk = x[: N * nb].reshape(N, nb)
        slack = float(max(blk[:, 2].max(), x[-1])) if nb == 5 else 0.0
        K = np.r_[K0, blk[:, -2]]
        omega = np.sqrt(2.0 * np.maximum(K, 0.0) / rotor_constants(self.params).M_s)
        p = blk[:, -1]
        h2 = float(np.sum(np.asarray(m.h2(p.reshape(1, -1))).ravel()) * m.dt_s)
        status = "failed" if not ok else ("soft" if slack > 1e-7 else "optimal")
        return NMPCSolution(status, str(st.get("return_status", "")), f, h2, p,
                            blk[:, 0] * m.ramp_pu_s, blk[:, 1] * BETA_SCALE_DEG, omega, slack,
                            int(st.get("iter_count", -1)))

    # ------------------------------------------------------------------ scheduler hook
    def _solve(self, state: PlantState, forecast: np.ndarray) -> Setpoint:
        """On/off rule around :meth:`solve_horizon`.

        * on: solve with the electrolyzer on; if only a soft solution exists (the rotor cannot
          carry ``P_min`` over the horizon) and ``p_prev <= SD``, stop; else use the plan;
        * off: stay off while the forecast never offers ``P_min``; else solve a start-up plan
          and start only if it needs no slack.
        """
        lim = self.limits
        on = bool(state.ael_on) and state.p_ael_pu > 0.0
        if not on and np.max(self._table.p_avail(forecast)) < lim.p_min_pu:
            self._warm = None
            return Setpoint(0.0, 0.0, 0.0, False, "E", "optimal", "off: forecast below P_min", 0.0)
        sol = self.solve_horizon(state, forecast, start=not on)
        if sol.status == "failed":
            self._warm = None
            return Setpoint(0.0, 0.0, 0.0, on, "E", "failed",
                            f"{self.options['solver']}: {sol.return_status}", 0.0)
        if sol.status == "soft" and (not on or state.p_ael_pu <= lim.shutdown_pu + 1e-9):
            self._warm = None
            why = ("start deferred" if not on else "stop") + \
                f": the rotor cannot carry P_min over the horizon (slack {sol.slack_pu_s:.3g} pu s)"
            return Setpoint(0.0, 0.0, 0.0, False, "E", "optimal", why, 0.0)
        msg = "" if sol.status == "optimal" else f"soft constraint active ({sol.slack_pu_s:.3g} pu s)"
        p0 = float(sol.p_ael_pu[0])
        return Setpoint(p0, float(dfig_power_for_ael_pu(p0, self.params.losses)),
                        float(sol.beta_deg[0]), True, "E", sol.status, msg, 0.0)
