"""Rolling-horizon convex scheduler: the LP/QP of :mod:`.problem` over a receding horizon.

Available power comes from the forecast wind through the turbine model (the steady MPPT power
of :func:`turbine_equilibrium`, less the chain losses, tabulated once per parameter set, and the
largest net aerodynamic power for the rotor-energy balance). The problem is built once and
updated in place: linear costs and bounds only.

Backends
--------
``"ipm"`` (default)
    The banded interior-point QP of :mod:`.ipm` (:class:`~.ipm.IpmBackend`): Mehrotra
    predictor-corrector with a banded Cholesky factorisation, numba-compiled, warm-started from
    the shifted previous solution; converges to 1e-9 in 9-14 iterations.
``"osqp"`` (default)
    OSQP directly on the scipy.sparse standard form (:class:`OsqpBackend`), warm-started,
    ``eps_abs = eps_rel = 1e-7`` and polishing; its default 1e-3 tolerance violates ramps by
    several % (performance-notes), and every setpoint is projected anyway.
``"cvxpy"``
    The same problem written independently in cvxpy with ``cp.Parameter`` (DPP: no
    recompilation), :class:`CvxpyModel`; its variables (``p``, ``eta``, ``K``, ``s``) and
    problem are inspectable, and ``extra_constraints(model) -> list`` is the hook for more.
``"highs"``
    highspy (LP, or QP when the kinetic-energy penalty is on), for the solver-agreement test.

Feasibility
-----------
With storage off (``storage=False``: ``p_k <= P_avail(v_k)``, the facts' LP) and a perfect
in-horizon forecast, a horizon of at least ``N >= P_max / (delta dt)`` steps keeps every solve
feasible: a level constraint ``s`` steps ahead binds the current move only through
``P_avail(s) + r s``, which cannot bind for ``r s >= P_max``.
Below that, or with imperfect forecasts, a later solve can find the wind fallen faster than the
ramp-down limit allows: the soft constraints (slack, penalty ``slack_penalty``) keep every solve
solvable; a slack at the first step is an infeasible instant (status ``"infeasible-soft"``: the
least-violation first move is used and projected; ``"infeasible-safe"`` if the projection must
trip the electrolyzer), a slack later in the horizon gives status ``"soft"``. Both are counted
in ``ScheduleTotals.infeasible_instants`` / visible per step.
With storage on, the rotor's kinetic energy adds a small buffer (about 1.8 s of rated power for
the default set).
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..errors import SchedulerError
from .base import PlantState, Scheduler, Setpoint
from .ipm import IpmBackend
from .milp import HighsBackend, _slack_status
from .problem import (
    SchedulingProblem,
    StageData,
    available_at_speed_pu,
    limits_from_params,
)
from .transcription import Transcription

__all__ = ["ConvexScheduler", "OsqpBackend", "CvxpyModel"]


class OsqpBackend:
    """OSQP on a :class:`Transcription`; variable bounds become identity rows.

    Parameters
    ----------
    tr : Transcription
    eps : float
        ``eps_abs = eps_rel``.
    polish : bool
    max_iter : int
    warm_start : bool
        Start from the previous solution shifted by one step.
    """

    def __init__(self, tr: Transcription, eps: float = 1e-7, polish: bool = True,
                 max_iter: int = 40000, warm_start: bool = True):
        import osqp

        self.tr = tr
        n = tr.n_var
        self._A = sp.vstack([tr.A, sp.identity(n, format="csc")], format="csc")
        P = sp.triu(tr.P, format="csc")
        self.s = osqp.OSQP()
        self.s.setup(P, tr.q, self._A, self._l(), self._u(), eps_abs=eps, eps_rel=eps,
                     polishing=polish, warm_starting=warm_start, max_iter=max_iter,
                     verbose=False)
        self.warm = warm_start
        self._x = None
        self.info = None

    def _l(self):
        return np.r_[self.tr.row_lo, self.tr.col_lo]

    def _u(self):
        return np.r_[self.tr.row_hi, self.tr.col_hi]

    def reset(self) -> None:
        """Drop the warm start."""
        self._x = None

    def solve(self):
        """Solve with the transcription's current data; returns ``(x, status, objective)``."""
        tr = self.tr
        self.s.update(q=tr.q, l=self._l(), u=self._u())
        if self.warm and self._x is not None:
            m = tr.A.shape[0]
            y = np.r_[tr.shifted_dual(self._y[:m]), tr.shifted(self._y[m:])]
            self.s.warm_start(x=tr.shifted(self._x), y=y)
        res = self.s.solve(raise_error=False)
        self.info = res.info
        if res.info.status_val != 1:
            self._x = None
            return res.x, f"OSQP: {res.info.status}", float("nan")
        self._x = np.asarray(res.x, dtype=float)
        self._y = np.asarray(res.y, dtype=float)
        return self._x, "optimal", tr.objective(self._x)


class CvxpyModel:
    """The scheduling problem written in cvxpy, parameterised for a rolling horizon.

    Attributes
    ----------
    p, s : cvxpy.Variable
        Electrolyzer power (pu), soft-constraint slack.
    eta : cvxpy.Variable or None
        Normalised hydrogen rate (piecewise-linear map only).
    K : cvxpy.Variable or None
        Kinetic energy (pu s), storage models only.
    params : dict of cvxpy.Parameter
        ``first_lo``, ``first_hi``, and ``dyn_rhs``/``k_star`` (storage) or ``avail``.
    problem : cvxpy.Problem
    """

    def __init__(self, problem: SchedulingProblem, n: int, solver: str = "OSQP",
                 eps: float = 1e-7, extra_constraints=None):
        if problem.on_off != "none":
            raise SchedulerError("the cvxpy peer implements on_off='none' only")
        pr, lim = problem, problem.limits
        dt, r = lim.dt_s, lim.ramp_step_pu
        self.problem_decl, self.n, self.solver, self.eps = problem, n, solver, eps
        self.p = cp.Variable(n, name="p_ael_pu")
        self.s = cp.Variable(n, nonneg=True, name="slack")
        P = {"first_lo": cp.Parameter(name="first_lo"), "first_hi": cp.Parameter(name="first_hi"),
             "term_hi": cp.Parameter(name="term_hi")}
        p, s = self.p, self.s
        cons = [p >= 0, p <= lim.p_max_pu, p[0] >= P["first_lo"], p[0] <= P["first_hi"],
                p[n - 1] <= P["term_hi"]]
        if n > 1:
            cons += [cp.diff(p) <= r, cp.diff(p) >= -r]
        if pr.h2_model == "quadratic":
            alpha, beta = pr.h2_quad
            self.eta = None
            obj = -dt * alpha * cp.sum(p) + 0.5 * dt * beta * cp.sum_squares(p)
        else:
            self.eta = eta = cp.Variable(n, name="eta_h2")
            cons += [eta >= 0]
            cons += [eta <= a * p + b for a, b in zip(pr.h2.origin_slope, pr.h2.origin_icpt,
                                                       strict=True)]
            obj = -dt * cp.sum(eta)
        w_s = (1.0 if pr.storage else dt)
        obj = obj + pr.slack_penalty * w_s * cp.sum(s)
        if pr.slack_quadratic > 0:
            obj = obj + 0.5 * pr.slack_quadratic * w_s * cp.sum_squares(s)
        self.K = None
        if pr.storage:
            self.K = K = cp.Variable(n, name="K_pu_s")
            m = pr.aero_slopes.size
            K_prev = cp.hstack([np.zeros(1), K[:-1]]) if n > 1 else np.zeros(1)
            if m > 1:
                self.a = a = cp.Variable(n, name="a_aero_pu")
                P["aero_rhs"] = cp.Parameter((n, m), name="aero_rhs")
                P["dyn_rhs"] = cp.Parameter(n, name="dyn_rhs")
                cons += [a - sig * K_prev <= P["aero_rhs"][:, j]
                         for j, sig in enumerate(pr.aero_slopes)]
                cons += [K - K_prev - dt * a + dt * pr.g1 * p <= P["dyn_rhs"]]
            else:
                self.a = None
                P["dyn_rhs"] = cp.Parameter(n, name="dyn_rhs")
                cons += [K - K_prev + dt * pr.g1 * p <= P["dyn_rhs"]]
            cons += [K >= 0, K <= pr.K_max,
                     K + s >= min(pr.K_min + pr.ke_reserve, pr.K_max)]
            if pr.ke_weight > 0:
                P["k_star"] = cp.Parameter(n, name="k_star")
                P["k_lin"] = cp.Parameter(n, name="k_lin")
                P["lin_const"] = cp.Parameter(name="lin_const")
                obj = (obj + 0.5 * pr.ke_weight * dt * cp.sum_squares(K - P["k_star"])
                       - dt * (P["k_lin"] @ K) + P["lin_const"])
        else:
            P["avail"] = cp.Parameter(n, name="avail")
            cons += [p - s <= P["avail"]]
        if pr.pitch_weight > 0:
            # pitch penalty pitch_cost sum_k c_k, telescoped as in the Transcription
            P["pitch_const"] = cp.Parameter(name="pitch_const")
            obj = obj - pr.pitch_cost * dt * pr.g1 * cp.sum(p) + P["pitch_const"]
            if pr.storage:
                obj = obj - pr.pitch_cost * self.K[n - 1]
        if extra_constraints is not None:
            cons += list(extra_constraints(self))
        self.params = P
        self.problem = cp.Problem(cp.Minimize(obj), cons)

    def set_data(self, d: StageData) -> None:
        """Copy one solve's :class:`StageData` into the parameters."""
        P = self.params
        P["first_lo"].value, P["first_hi"].value = d.first_lo, d.first_hi
        P["term_hi"].value = min(d.term_hi, 1e6)          # inf: no tail (a finite stand-in)
        if "aero_rhs" in P:
            P["aero_rhs"].value = d.dyn_rhs.reshape(P["aero_rhs"].shape)
            dyn = -self.problem_decl.limits.dt_s * self.problem_decl.g0 * d.u_bar
            dyn[0] += d.K0
            P["dyn_rhs"].value = dyn
        elif "dyn_rhs" in P:
            P["dyn_rhs"].value = d.dyn_rhs
        if "k_star" in P:
            P["k_star"].value = d.k_star
            P["k_lin"].value = d.k_lin
            P["lin_const"].value = self.problem_decl.limits.dt_s * float(np.dot(d.k_lin,
                                                                                d.k_star))
        if "avail" in P:
            P["avail"].value = d.avail
        if "pitch_const" in P:
            P["pitch_const"].value = d.pitch_const

    def solve(self):
        """Solve; returns ``(x, status, objective)`` with x in the :class:`Transcription` order."""
        opts = {}
        if self.solver == "OSQP":
            opts = {"eps_abs": self.eps, "eps_rel": self.eps, "max_iter": 40000,
                    "polishing": True}
        with warnings.catch_warnings():
            # cvxpy reports an inaccurate solve as a UserWarning and as the status: use the status
            warnings.filterwarnings("ignore", message="Solution may be inaccurate",
                                    category=UserWarning)
            self.problem.solve(solver=self.solver, warm_start=True, **opts)
        st = self.problem.status
        if st != cp.OPTIMAL or self.p.value is None:
            return None, f"cvxpy/{self.solver}: {st}", float("nan")
        parts = [self.p.value] + ([self.eta.value] if self.eta is not None else [])
        parts += [self.K.value] if self.K is not None else []
        return np.concatenate(parts + [self.s.value]), "optimal", float(self.problem.value)


class ConvexScheduler(Scheduler):
    """Rolling-horizon LP/QP on the forecast wind (see the module docstring).

    Parameters
    ----------
    params : SystemParams
    dt_s : float
        Step (s).
    horizon_s : float, optional
        Default ``2 ceil(P_max / (delta dt))`` steps.
    backend : {"ipm", "osqp", "cvxpy", "highs"}
        ``"ipm"`` (default): the banded interior point of :mod:`.ipm` (exact to 1e-9, about
        10x faster than OSQP on this problem); the others as in the module docstring.
    storage : bool
        Rotor kinetic energy as a state (default True).
    on_off : {"none", "relaxed"}
        Relaxation of the on/off decision (osqp/highs backends for "relaxed").
    eps : float
        OSQP tolerance.
    ke_weight : float, optional
        Off-MPPT speed penalty weight (None: from the Cp curvature; 0: none).
    h2_model : {"quadratic", "pwl"}
        Hydrogen objective: the concave quadratic fit ``alpha p - 1/2 beta p^2`` of the
        electrolyzer map (default: a QP, which OSQP solves in ~10x fewer iterations than the
        LP form) or the piecewise-linear upper map (``h2_segments`` lines; an LP when
        ``ke_weight=0`` or ``storage=False``).
    aero_lines : int
        Upper lines of the aerodynamic power in the kinetic energy (default 7; 0: one constant,
        the maximum over the speed range -- about 4x faster, but optimistic off MPPT: the
        plan then over-draws a slow rotor and trips more often), see
        :meth:`SchedulingProblem.from_params`.
    on_threshold : float
        A first move below ``on_threshold * P_min`` means "off" (rounding of the relaxation).
    ke_reserve_pu_s : float
        Kinetic energy kept above ``K(omega_B)`` in the plan (pu s), default 0.
    pitch_weight : float
        Penalty on the energy the plan curtails with the pitch, in kg of hydrogen per pu s of
        curtailed energy (pu of P_base times seconds), default 0.0 (curtailment free, the
        previous objective); see :meth:`SchedulingProblem.from_params`.
    qp_steps : int, optional
        Two-fidelity horizon: the LP/QP (rotor storage, Cp lines, hydrogen map) covers the first
        ``qp_steps`` steps, the rest of the horizon is storage-free and enters as one bound on
        the last QP power (:func:`~.problem.tail_ramp_bound`, the backward pass of the exact
        two-pass envelope: from there the electrolyzer can still ramp down to every later
        available power). Default ``None``: twice the full-ramp time ``2 ceil(P_max / (delta
        dt))`` (the default horizon, so a default scheduler is one QP); ``0``: the QP over the
        whole horizon. The rotor's buffer (about 1.8 s of rated power) matters for the next
        tens of seconds only; a 300-s horizon then costs about what a 40-step one does.
    speed_feedback : bool
        Cap the move at the tracking-curve power at the measured speed (off by default; it
        trades the pre-ramping ahead of gusts for robustness to the model mismatch).
    h2_segments : int
    slack_penalty, slack_quadratic : float
        Linear (exact) and optional quadratic penalty on the soft-constraint slack.
    cvxpy_solver : str
        Solver of the cvxpy backend ("OSQP", "CLARABEL", "HIGHS").
    extra_constraints : callable, optional
        cvxpy hook ``f(model: CvxpyModel) -> list of constraints``.
    """

    name = "convex"
    _options = {"backend": "ipm", "storage": True, "on_off": "none", "eps": 1e-7,
                "ke_weight": None, "h2_model": "quadratic", "h2_segments": 8,
                "slack_penalty": 50.0, "slack_quadratic": 0.0, "aero_lines": 7, "on_threshold": 0.5,
                "ke_reserve_pu_s": 0.0, "speed_feedback": False, "pitch_weight": 0.0,
                "aero_line_steps": 0, "qp_steps": None, "cvxpy_solver": "OSQP",
                "extra_constraints": None, "warm_start": True}

    def _default_horizon_steps(self, params, dt_s):
        lim = limits_from_params(params, dt_s)
        return max(2, 2 * int(np.ceil(lim.p_max_pu / lim.ramp_step_pu - 1e-9)))

    def _setup(self) -> None:
        o = self.options
        if o["backend"] not in ("ipm", "osqp", "cvxpy", "highs"):
            raise SchedulerError(f"backend = {o['backend']!r} is not 'ipm', 'osqp', 'cvxpy' or "
                                 "'highs'")
        if o["on_off"] not in ("none", "relaxed"):
            raise SchedulerError(f"on_off = {o['on_off']!r}: the convex scheduler takes 'none' "
                                 "or 'relaxed' (binaries: MILPScheduler)")
        kw = 0.0 if not o["storage"] else o["ke_weight"]
        self.problem = SchedulingProblem.from_params(
            self.params, self.dt_s, storage=o["storage"], on_off=o["on_off"], ke_weight=kw,
            h2_segments=o["h2_segments"], slack_penalty=o["slack_penalty"],
            h2_model=o["h2_model"] if o["on_off"] == "none" else "pwl",
            slack_quadratic=o["slack_quadratic"], aero_lines=o["aero_lines"],
            ke_reserve_pu_s=o["ke_reserve_pu_s"], limits=self.limits,
            pitch_weight=o["pitch_weight"], aero_line_steps=o["aero_line_steps"])
        full = self._default_horizon_steps(self.params, self.dt_s)
        q = o["qp_steps"]
        if q is not None and (int(q) != q or q < 0):
            raise SchedulerError(f"qp_steps = {q!r} must be None or an integer >= 0")
        self.qp_steps = (self.n_horizon if q == 0 else
                         min(self.n_horizon, full if q is None else max(int(q), 1)))
        self.transcription = Transcription(self.problem, self.qp_steps)
        if o["backend"] == "ipm":
            self.backend = IpmBackend(self.transcription, warm_start=o["warm_start"])
        elif o["backend"] == "osqp":
            self.backend = OsqpBackend(self.transcription, o["eps"], warm_start=o["warm_start"])
        elif o["backend"] == "highs":
            self.backend = HighsBackend(self.transcription)
        else:
            self.backend = CvxpyModel(self.problem, self.qp_steps, o["cvxpy_solver"], o["eps"],
                                      o["extra_constraints"])
        self.name = f"convex-{o['backend']}"
        self.last_plan = None

    def reset(self) -> None:
        self.last_plan = None
        if hasattr(self.backend, "reset"):
            self.backend.reset()

    def _solve(self, state: PlantState, forecast: np.ndarray) -> Setpoint:
        tr, w = self.transcription, self.qp_steps
        d = tr.update(state.p_ael_pu, state.ael_on, state.omega_pu, forecast[:w],
                      v_tail=forecast[w:])
        if isinstance(self.backend, CvxpyModel):
            self.backend.set_data(d)
        x, status, obj = self.backend.solve()
        if status != "optimal":
            return Setpoint(0.0, 0.0, 0.0, False, "E", "solver-error", status, 0.0)
        plan = tr.unpack(x, obj)
        self.last_plan = plan
        st, msg = _slack_status(plan.s)
        p1 = float(plan.p[0])
        if self.options["speed_feedback"]:
            # never ramp up beyond the tracking-curve power at the measured speed: the plan's
            # energy model is optimistic off MPPT (a rotor below its MPPT speed captures less)
            cap = max(float(available_at_speed_pu(self.params, state.omega_pu)),
                      state.p_ael_pu if state.ael_on else 0.0)
            p1 = min(p1, max(cap, self.limits.startup_pu if not state.ael_on else 0.0))
        on = bool(plan.u[0] > 0.5) if plan.u is not None else (
            p1 > 0.0 and p1 >= self.options["on_threshold"] * self.limits.p_min_pu)
        return Setpoint(p1, 0.0, 0.0, on, "N", st, msg, 0.0)
