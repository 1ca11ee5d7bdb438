"""Rolling-horizon convex scheduler: the LP/QP of :mod:`.problem` over a receding horizon.

Available power comes from the forecast wind through the turbine model (the steady MPPT power
of :func:`turbine_equilibrium`, less the chain losses, tabulated once per parameter set, and the
largest net aerodynamic power for the rotor-energy balance). The problem is built once and
updated in place: linear costs and bounds only.

Backends
--------
``"ipm"`` (default)
    The banded interior-point QP of :mod:`.backends.ipm` (:class:`~.backends.ipm.IpmBackend`): Mehrotra
    predictor-corrector with a banded Cholesky factorisation, numba-compiled, warm-started from
    the shifted previous solution; converges to 1e-9 in about 11 iterations on the default
    problem.
``"osqp"``
    OSQP directly on the scipy.sparse standard form (:class:`~.backends.osqp.OsqpBackend`), warm-started,
    ``eps_abs = eps_rel = 1e-7`` and polishing; its default 1e-3 tolerance violates ramps by
    several % (performance-notes), and every setpoint is projected anyway.
``"cvxpy"``
    The same problem written independently in cvxpy with ``cp.Parameter`` (DPP: no
    recompilation), :class:`~.backends.cvxpy.CvxpyModel`; its variables (``p``, ``eta``, ``K``, ``s``) and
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

Stops
-----
The LP/QP relaxes the on/off decision, and a stop costs the restart time (60 s by default) that
its horizon does not see; where its plan leaves P_min, the stop is timed by
:class:`~.stop_planning.StopPlanner` (option ``stop_planning``): the best single-stop pattern
over the restart time and the ramp back, each a convex problem with the pattern fixed.
"""

from __future__ import annotations

import numpy as np

from ..errors import SchedulerError
from .backends.cvxpy import CvxpyModel
from .backends.highs import HighsBackend
from .backends.ipm import IpmBackend
from .backends.osqp import OsqpBackend
from .problem import SchedulingProblem, available_at_speed_pu, limits_from_params
from .scheduler import MAX_PROBLEM_STEPS, Scheduler
from .stop_planning import StopPlanner
from .transcription import Transcription
from .types import PlantState, Setpoint, slack_status

__all__ = ["ConvexScheduler"]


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
        ``"ipm"`` (default): the banded interior point of :mod:`.backends.ipm` (exact to 1e-9, about
        10x faster than OSQP on this problem); the others as in the module docstring.
    storage : bool
        Rotor kinetic energy as a state (default True).
    on_off : {"none"}
        The on/off decision is relaxed by the origin envelope of the hydrogen map and decided by
        the projection (minimum on/off times, allowances). ``"relaxed"`` (explicit u, v, w in
        [0, 1]) was removed: its fractional starts made 0.27 kg with 300 starts on the README
        wind (HiGHS) and needed 415 fallbacks and 194 s with OSQP; on/off is planned by the
        :class:`~.milp.MILPScheduler` (binaries) instead.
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
    stop_planning : bool
        Time the stops with the on/off model (default True, with storage): whenever the relaxed
        plan leaves P_min within its horizon, :class:`~.stop_planning.StopPlanner` solves the
        same problem with each reachable single-stop pattern fixed (on at P_min or more up to
        the stop, off for the restart time, then relaxed: stay off or start from the start-up
        allowance) and "no stop", over a window of the restart time plus the QP's steps; the
        best pattern gives the move and the on/off decision, unless the latest stop searched
        is best (undecided: the relaxed plan's move). Always the interior-point backend; 13-14
        solves of 90 steps, in those steps only. Off: the relaxed plan's move, which sees no restart time (on the 9 m/s README
        wind it stopped 12 s late, after the deepest part of the lull, and restarted after the
        wind had returned: 98.66 % of the offline optimum against 99.67 % with the planning).
    stop_window_s : float, optional
        Window of the stop planning (s); default the restart time plus the QP's horizon.
    """

    name = "convex"
    plans_lull_stops = True
    max_problem_steps = MAX_PROBLEM_STEPS
    _options = {"backend": "ipm", "storage": True, "on_off": "none", "eps": 1e-7,
                "ke_weight": None, "h2_model": "quadratic", "h2_segments": 8,
                "slack_penalty": 50.0, "slack_quadratic": 0.0, "aero_lines": 7, "on_threshold": 0.5,
                "ke_reserve_pu_s": 0.0, "speed_feedback": False, "pitch_weight": 0.0,
                "aero_line_steps": 0, "qp_steps": None, "cvxpy_solver": "OSQP",
                "extra_constraints": None, "warm_start": True, "stop_planning": True,
                "stop_window_s": None}

    def _default_horizon_steps(self, params, dt_s):
        lim = limits_from_params(params, dt_s)
        return max(2, 2 * int(np.ceil(lim.p_max_pu / lim.ramp_step_pu - 1e-9)))

    def _solved_steps(self) -> int:
        """Steps of the QP (option ``qp_steps``; the rest of the horizon is the LP tail)."""
        full = self._default_horizon_steps(self.params, self.dt_s)
        q = self.options["qp_steps"]
        if q is not None and (int(q) != q or q < 0):
            raise SchedulerError(f"qp_steps = {q!r} must be None or an integer >= 0")
        return (self.n_horizon if q == 0 else
                min(self.n_horizon, full if q is None else max(int(q), 1)))

    def _setup(self) -> None:
        o = self.options
        if o["backend"] not in ("ipm", "osqp", "cvxpy", "highs"):
            raise SchedulerError(f"backend = {o['backend']!r} is not 'ipm', 'osqp', 'cvxpy' or "
                                 "'highs'")
        if o["on_off"] != "none":
            raise SchedulerError(f"on_off = {o['on_off']!r}: the convex scheduler takes 'none' "
                                 "only ('relaxed' was removed: fractional starts; binaries: "
                                 "MILPScheduler)")
        kw = 0.0 if not o["storage"] else o["ke_weight"]
        self.problem = SchedulingProblem.from_params(
            self.params, self.dt_s, storage=o["storage"], on_off=o["on_off"], ke_weight=kw,
            h2_segments=o["h2_segments"], slack_penalty=o["slack_penalty"],
            h2_model=o["h2_model"] if o["on_off"] == "none" else "pwl",
            slack_quadratic=o["slack_quadratic"], aero_lines=o["aero_lines"],
            ke_reserve_pu_s=o["ke_reserve_pu_s"], limits=self.limits,
            pitch_weight=o["pitch_weight"], aero_line_steps=o["aero_line_steps"])
        self.qp_steps = self._solved_steps()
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
        self.stop_planner = None
        if o["stop_planning"] and o["storage"]:
            n_on, n_off = self.onoff.steps(self.dt_s)
            ws = o["stop_window_s"]
            if ws is not None and not (np.isfinite(float(ws)) and float(ws) > n_off * self.dt_s):
                raise SchedulerError(f"stop_window_s = {ws!r} must be None or a number of seconds "
                                     f"above the restart time {n_off * self.dt_s:g} s")
            n_after = self.qp_steps if ws is None else max(
                int(np.ceil(float(ws) / self.dt_s - 1e-9)) - n_off, 1)
            ramp = int(np.ceil(self.limits.p_max_pu / self.limits.ramp_step_pu - 1e-9))
            self.stop_planner = StopPlanner(self.problem, n_on, n_off, n_after,
                                            max(n_after - ramp, 1))
        self._forecast_full = None

    @property
    def forecast_steps(self) -> int:
        n = super().forecast_steps
        return n if self.stop_planner is None else max(n, self.stop_planner.window)

    def step(self, state: PlantState, forecast) -> Setpoint:
        # the stop planner looks past the horizon: keep the whole forecast of this step
        self._forecast_full = np.asarray(forecast, dtype=float).ravel()
        return super().step(state, forecast)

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
        st, msg = slack_status(plan.s)
        p1 = float(plan.p[0])
        if self.options["speed_feedback"]:
            # never ramp up beyond the tracking-curve power at the measured speed: the plan's
            # energy model is optimistic off MPPT (a rotor below its MPPT speed captures less)
            cap = max(float(available_at_speed_pu(self.params, state.omega_pu)),
                      state.p_ael_pu if state.ael_on else 0.0)
            p1 = min(p1, max(cap, self.limits.startup_pu if not state.ael_on else 0.0))
        on = bool(plan.u[0] > 0.5) if plan.u is not None else (
            p1 > 0.0 and p1 >= self.options["on_threshold"] * self.limits.p_min_pu)
        thr = self.options["on_threshold"] * self.limits.p_min_pu
        if self.stop_planner is not None and state.ael_on and float(np.min(plan.p)) < thr:
            # the relaxed plan leaves P_min in its horizon: time the stop with the on/off model
            fc = self._forecast_full if self._forecast_full is not None else forecast
            ch = self.stop_planner.choose(state, fc)
            if ch is not None:
                on = ch.stop_step != 0
                p1 = ch.p_first_pu if on else 0.0
                msg = (f"{msg}; " if msg else "") + (
                    "stop planned now" if not on else
                    f"stop planned in {ch.stop_step} steps" if ch.stop_step is not None else
                    "no stop in the window")
        return Setpoint(p1, 0.0, 0.0, on, "N", st, msg, 0.0)
