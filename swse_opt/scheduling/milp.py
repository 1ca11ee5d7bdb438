"""HiGHS backend and the on/off MILP scheduler (minutes-scale planning).

The on/off logic uses explicit binaries (the minimum up/down form of Rajan & Takriti, IBM research report, 2005):
on ``u``, start ``v``, stop ``w`` with ``P_min u <= p <= P_max u``,
``p_k - p_{k-1} <= r u_{k-1} + SU v_k``, ``p_{k-1} - p_k <= r u_k + SD w_k``,
``u_k - u_{k-1} = v_k - w_k``, minimum up ``sum_{last MU} v <= u_k`` and down
``sum_{last MD} w <= 1 - u_k`` -- rather than semi-continuous variables (HiGHS 1.12 issues
#3015/#2782, and a plain ramp from 0 can never reach P_min > r). Returned solutions are checked
for row feasibility before use.
"""

from __future__ import annotations

import numpy as np

from ..errors import SchedulerError
from .base import PlantState, Scheduler, Setpoint
from .problem import SchedulingProblem
from .transcription import Transcription

__all__ = ["HighsBackend", "MILPScheduler", "quiet_highs"]


def quiet_highs():
    """A ``highspy.Highs`` with its output off, and without the licence banner that the first
    instance in a process prints from C++ straight to the standard output (file descriptor 1 is
    pointed at ``os.devnull`` while it is built; Python's ``sys.stdout`` is flushed first)."""
    import os
    import sys

    import highspy

    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno() if hasattr(sys.stdout, "fileno") else 1
    except (OSError, ValueError):        # a captured stdout (pytest, notebooks) has no fd
        fd = 1
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            h = highspy.Highs()
    finally:
        os.dup2(saved, fd)
        os.close(saved)
    h.setOptionValue("output_flag", False)
    return h


class HighsBackend:
    """A :class:`Transcription` passed to HiGHS once; bounds and costs updated per solve.

    Parameters
    ----------
    tr : Transcription
    time_limit_s : float, optional
        HiGHS time limit (s).
    mip_rel_gap : float
        Relative MIP gap.
    """

    def __init__(self, tr: Transcription, time_limit_s: float | None = None,
                 mip_rel_gap: float = 1e-6):
        import highspy

        self.tr = tr
        h = quiet_highs()
        if time_limit_s is not None:
            h.setOptionValue("time_limit", float(time_limit_s))
        h.setOptionValue("mip_rel_gap", float(mip_rel_gap))
        lp = highspy.HighsLp()
        A = tr.A.tocsc()
        lp.num_col_, lp.num_row_ = tr.n_var, A.shape[0]
        lp.col_cost_ = tr.q
        lp.col_lower_, lp.col_upper_ = tr.col_lo, tr.col_hi
        lp.row_lower_, lp.row_upper_ = tr.row_lo, tr.row_hi
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr
        lp.a_matrix_.index_ = A.indices
        lp.a_matrix_.value_ = A.data
        self.mip = bool(np.any(tr.integrality))
        if self.mip:
            lp.integrality_ = [highspy.HighsVarType.kInteger if i else
                               highspy.HighsVarType.kContinuous for i in tr.integrality]
        model = highspy.HighsModel()
        model.lp_ = lp
        if tr.is_qp:
            if self.mip:
                raise SchedulerError("HiGHS cannot solve a mixed-integer QP: set ke_weight=0")
            H = _lower(tr.P)
            model.hessian_.dim_ = tr.n_var
            model.hessian_.format_ = highspy.HessianFormat.kTriangular
            model.hessian_.start_ = H.indptr
            model.hessian_.index_ = H.indices
            model.hessian_.value_ = H.data
        h.passModel(model)
        self.h = h
        self._idx_c = np.arange(tr.n_var, dtype=np.int32)
        self._idx_r = np.arange(A.shape[0], dtype=np.int32)
        self._kOptimal = highspy.HighsModelStatus.kOptimal

    def solve(self):
        """Solve with the transcription's current data.

        Returns
        -------
        (x, status, objective) : (numpy.ndarray, str, float)
            ``status`` is ``"optimal"`` or the HiGHS model status text.
        """
        tr, h = self.tr, self.h
        n, m = tr.n_var, self._idx_r.size
        h.changeColsCost(n, self._idx_c, tr.q)
        h.changeColsBounds(n, self._idx_c, tr.col_lo, tr.col_hi)
        h.changeRowsBounds(m, self._idx_r, tr.row_lo, tr.row_hi)
        h.run()
        ms = h.getModelStatus()
        if ms != self._kOptimal and not self.mip:   # a stale hot start can fail: solve afresh
            h.clearSolver()
            h.run()
            ms = h.getModelStatus()
        info = h.getInfo()
        self.dual_bound = float(info.mip_dual_bound) if self.mip else float("nan")
        self.mip_gap = float(info.mip_gap) if self.mip else 0.0
        x = np.asarray(h.getSolution().col_value, dtype=float)
        if ms != self._kOptimal or x.size != n:
            return x, h.modelStatusToString(ms), float("nan")
        ax = tr.A @ x
        viol = max(float(np.max(tr.row_lo - ax, initial=0.0)),
                   float(np.max(ax - tr.row_hi, initial=0.0)))
        if viol > 1e-6:
            return x, f"row infeasibility {viol:.3g} in the returned solution", float("nan")
        return x, "optimal", tr.objective(x)


def _lower(P):
    import scipy.sparse as sp

    return sp.tril(P, format="csc")


class MILPScheduler(Scheduler):
    """Rolling-horizon MILP with explicit on/start/stop binaries (HiGHS).

    Meant for minutes-scale planning: on/off with minimum up/down times, start-up/shut-down
    allowances and start costs. By default without the rotor's kinetic energy (5 s of storage
    do not matter on this time scale): ``p_k <= P_avail(v_k)`` (soft).

    Parameters
    ----------
    params : SystemParams
    dt_s : float
        Step (s).
    horizon_s : float, optional
        Default: twice the full-ramp time ``P_max / delta`` rounded up to steps, at least 10.
    storage : bool
        Rotor kinetic energy as a state (default False).
    start_cost_kg : float
        Hydrogen-equivalent cost of one start (kg).
    min_up_s, min_down_s : float
        Minimum up and down times (s).
    time_limit_s : float
        HiGHS time limit per solve (s); a solve that stops at the limit is not optimal and
        triggers the fallback.
    mip_rel_gap : float
    h2_segments : int
        Lines of the hydrogen map.
    """

    name = "milp"
    _options = {"storage": False, "start_cost_kg": 0.0, "min_up_s": 0.0, "min_down_s": 0.0,
                "time_limit_s": 10.0, "mip_rel_gap": 1e-6, "h2_segments": 8,
                "slack_penalty": 1e3}

    def _default_horizon_steps(self, params, dt_s):
        from .problem import limits_from_params

        lim = limits_from_params(params, dt_s)
        return max(10, 2 * int(np.ceil(lim.p_max_pu / lim.ramp_step_pu - 1e-9)))

    def _setup(self) -> None:
        o = self.options
        self.problem = SchedulingProblem.from_params(
            self.params, self.dt_s, storage=o["storage"], on_off="binary",
            start_cost_kg=o["start_cost_kg"], min_up_s=o["min_up_s"],
            min_down_s=o["min_down_s"], ke_weight=0.0, h2_segments=o["h2_segments"],
            slack_penalty=o["slack_penalty"], limits=self.limits)
        self.transcription = Transcription(self.problem, self.n_horizon)
        self.backend = HighsBackend(self.transcription, o["time_limit_s"], o["mip_rel_gap"])
        self.reset()

    def reset(self) -> None:
        self._last_on = None
        self._count = 10 ** 9
        self.last_plan = None

    def _solve(self, state: PlantState, forecast: np.ndarray) -> Setpoint:
        on = bool(state.ael_on and state.p_ael_pu > 0)
        self._count = self._count + 1 if on == self._last_on else (
            10 ** 9 if self._last_on is None else 1)
        self._last_on = on
        tr = self.transcription
        tr.update(state.p_ael_pu, on, state.omega_pu, forecast,
                  steps_on0=self._count if on else 0, steps_off0=self._count if not on else 0)
        x, status, obj = self.backend.solve()
        if status != "optimal":
            return Setpoint(0.0, 0.0, 0.0, False, "E", "solver-error", f"HiGHS: {status}", 0.0)
        plan = tr.unpack(x, obj)
        self.last_plan = plan
        st, msg = _slack_status(plan.s)
        return Setpoint(float(plan.p[0]), 0.0, 0.0, bool(plan.u[0] > 0.5), "N", st, msg, 0.0)


def _slack_status(s, tol: float = 1e-6) -> tuple[str, str]:
    """Status from the soft-constraint slack: infeasible first step, later, or none."""
    if s[0] > tol:
        return "infeasible-soft", f"soft constraint violated at the first step by {s[0]:.3g}"
    if np.any(s > tol):
        k = int(np.argmax(s > tol))
        return "soft", f"soft constraint active from step {k} (max {float(s.max()):.3g})"
    return "optimal", ""
