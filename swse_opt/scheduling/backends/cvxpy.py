"""The scheduling problem written independently in cvxpy (DPP Parameters, any cvxpy solver).

:class:`CvxpyModel` is the peer of :class:`~..transcription.Transcription` for the convex
scheduler's ``backend="cvxpy"``, the solver-agreement tests and the benchmarks.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np

from ...errors import SchedulerError
from ..problem import SchedulingProblem, StageData

__all__ = ["CvxpyModel"]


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
