"""The hydrogen scheduling problem, declared once, apart from its transcription and solvers.

Time scale: seconds to minutes, step ``dt``. Per step ``k`` (wind ``v_k`` held over the step):

* state: rotor kinetic energy ``K = 1/2 M omega^2`` (pu s, :mod:`.plant`), electrolyzer power
  ``p`` (pu, eqs. 12-13: the DFIG power less the chain losses) and on/off ``u``;
* inputs: the change of ``p`` (eq. 14, ramp ``r = min{delta_AEL, delta_wind} dt``) and the pitch
  (curtailment: any aerodynamic power below the maximum may be shed, "free disposal");
* constraints: ``omega_B <= omega <= omega_C`` (as ``K_min <= K <= K_max``); ``P_min <= p <= P_max``
  when on, ``p = 0`` when off (eq. 15), ``P_max = min(P_rated, power the DFIG rating delivers)``;
  start-up allowance (a jump 0 -> SU) and shut-down allowance (a stop from at most SD);
  rotor energy ``K_k <= K_{k-1} + dt (a_k - d(p_k))`` ("<=": the pitch may shed power) with
  ``a_k`` the net aerodynamic power, bounded either by its maximum over the speed range at
  ``v_k`` (one constant, valid for upper bounds) or by fixed-slope upper lines in the kinetic
  energy ``a_k <= sigma_j K_{k-1} + b_j(v_k)`` (Cp's speed dependence as in Hovgaard et al.;
  evaluated at the start of the step, an approximation, not a bound), and ``d(p) = g1 p + g0 u`` the DFIG power (affine,
  exact with ``losses.c2 = 0``; otherwise the tangent at P_max, a slight underestimate);
* objective: hydrogen mass ``sum dt h(p_k)``, ``h`` from the electrolyzer model (Faraday
  efficiency included) as a piecewise-linear concave upper approximation (:class:`HydrogenMap`),
  or its concave quadratic fit (the QP form), minus optional start costs (kg) and, for the
  rolling horizon, a penalty on the kinetic energy's distance from the MPPT speed (first order
  where the speed is clipped at a limit, second order from the Cp curvature otherwise) standing
  in for the aerodynamic efficiency lost off MPPT, and an optional pitch (curtailment) penalty
  ``pitch_weight`` (kg per pu s) on the energy the plan neither converts nor stores,
  ``c_k = dt a_max(v_k) - dt d(p_k) - (K_k - K_{k-1})`` with storage (the slack of the energy
  inequality against the constant aerodynamic bound: exactly the pitch with ``aero_lines=0``, the
  pitch plus the off-MPPT loss otherwise), ``c_k = dt g1 (P_avail(v_k) - p_k)`` without. By
  default (``pitch_weight=0``) pitch is the free disposal of the energy inequality.

:class:`SchedulingProblem` holds the declaration; :class:`~.transcription.Transcription`
(:mod:`.transcription`) turns it into a sparse standard form over a horizon (``l <= A x <= u``, bounds, integrality), built once and updated in
place per solve (bounds and linear costs only); solvers live in :mod:`.convex` (OSQP direct, the
cvxpy peer) and :mod:`.milp` (HiGHS).

The parts it is declared from live in modules of their own, and are re-exported here under
their old names: :mod:`.limits` (:class:`Limits`), :mod:`.hydrogen_map` (the hydrogen rate, its
map and quadratic fit), :mod:`.availability` (the available power and its table) and
:mod:`.aero_lines` (the aerodynamic upper lines and the off-MPPT weight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..components.chain_losses import dfig_power_for_ael_pu
from ..components.rotor import kinetic_energy_pu_s, rotor_constants
from ..errors import SchedulerError
from ..memo import cached
from ..params import SystemParams
from .aero_lines import _envelope_mask, aero_upper_lines, ke_curvature_weight
from .availability import (
    AvailabilityTable,
    availability_table,
    available_at_speed_pu,
    tail_ramp_bound,
)
from .hydrogen_map import (
    HydrogenMap,
    h2_rate_kg_s_of_pu,
    hydrogen_map,
    hydrogen_rate_function,
    quadratic_h2_fit,
)
from .limits import Limits, limits_from_params
from .plant import planning_params

__all__ = ["Limits", "limits_from_params", "available_at_speed_pu", "h2_rate_kg_s_of_pu",
           "HydrogenMap", "hydrogen_map", "hydrogen_rate_function", "AvailabilityTable", "availability_table",
           "SchedulingProblem", "ke_curvature_weight", "aero_upper_lines", "quadratic_h2_fit",
           "StageData", "tail_ramp_bound"]


@dataclass(frozen=True)
class SchedulingProblem:
    """Declaration of the scheduling problem (data only; see the module docstring).

    Build with :meth:`from_params`. Transcribe with :class:`~.transcription.Transcription`
    (over a horizon),
    solve with a backend of :mod:`.convex` or :mod:`.milp`.

    Attributes
    ----------
    params : SystemParams
    limits : Limits
    h2 : HydrogenMap
    table : AvailabilityTable
    storage : bool
        Rotor kinetic energy as a state (False: ``p_k <= P_avail(v_k)`` instead, the facts'
        storage-free LP).
    on_off : {"none", "relaxed", "binary"}
        ``"none"``: p in [0, P_max] with the origin envelope of the hydrogen map (the convex
        relaxation without an on/off variable); ``"relaxed"``: explicit u, start v, stop w in
        [0, 1]; ``"binary"``: the same as binaries (MILP).
    M_s, K_min, K_max : float
        Inertia constant (s) and kinetic-energy range (pu s) from ``omega_B``, ``omega_C``.
    g1, g0 : float
        DFIG power ``d = g1 p + g0`` while on (pu/pu, pu).
    start_cost_kg : float
        Cost of one start, in kg of hydrogen.
    min_up_steps, min_down_steps : int
        Minimum up/down times (steps), on/off modes only.
    ke_weight : float
        Weight of ``1/2 w (K - K*)^2`` per step (normalised hydrogen per (pu s)^2).
    slack_penalty : float
        Penalty per pu (s) of soft-constraint violation, in normalised hydrogen units.
    pitch_weight : float
        Cost of the curtailed (pitched-off) energy, in kg of hydrogen per pu s (pu of P_base
        times seconds); 0 (default): curtailment is free. See the module docstring for the
        curtailed energy ``c_k`` it multiplies.
    """

    params: SystemParams = field(repr=False)
    limits: Limits
    h2: HydrogenMap = field(repr=False)
    table: AvailabilityTable = field(repr=False)
    storage: bool
    on_off: str
    M_s: float
    K_min: float
    K_max: float
    g1: float
    g0: float
    start_cost_kg: float = 0.0
    min_up_steps: int = 0
    min_down_steps: int = 0
    ke_weight: float = 0.0
    slack_penalty: float = 1e3
    h2_model: str = "pwl"
    h2_quad: tuple = (0.0, 0.0)
    slack_quadratic: float = 0.0
    ke_reserve: float = 0.0
    ke_lambda: float = 0.0
    aero_slopes: np.ndarray = field(default_factory=lambda: np.zeros(1), repr=False,
                                    compare=False)
    aero_icpt: np.ndarray | None = field(default=None, repr=False, compare=False)
    pitch_weight: float = 0.0
    aero_line_steps: int = 0

    def aero_rhs(self, v_mps) -> np.ndarray:
        """Intercepts ``b_j(v)`` of the aerodynamic upper lines (pu), shape (len(v), m)."""
        v = np.asarray(v_mps, dtype=float)
        if self.aero_icpt is None:
            return self.table.a_max(v)[:, None]
        # linear interpolation of every line at once, held at the grid's ends (np.interp's)
        tv, icpt, keep = self._aero_interp
        # (np.clip costs several times these minimum/maximum calls on a horizon's arrays)
        i = np.minimum(np.maximum(np.searchsorted(tv, v) - 1, 0), tv.size - 2)
        f = np.minimum(np.maximum((v - tv[i]) / (tv[i + 1] - tv[i]), 0.0), 1.0)[:, None]
        b = icpt[i] * (1.0 - f) + icpt[i + 1] * f
        # lines off the lower envelope at both neighbouring grid winds are dropped (+inf):
        # they cannot bind, and the redundant rows slow ADMM down several times
        return np.where(keep[i], b, np.inf)

    @cached_property
    def _aero_interp(self) -> tuple:
        """Grid (m/s), intercepts (grid x lines) and the lines kept per grid interval."""
        keep = self._aero_keep
        return (self.table.v_mps, np.asarray(self.aero_icpt, dtype=float),
                keep[:-1] | keep[1:])

    @property
    def _aero_keep(self) -> np.ndarray:
        return cached(self.params, f"aero_keep{self.aero_slopes.tobytes().hex()}",
                      lambda q: _envelope_mask(q, self.aero_slopes, self.aero_icpt),
                      on=(self.params.turbine, self.params.drivetrain, self.params.dfig))

    @classmethod
    def from_params(cls, params: SystemParams, dt_s: float = 1.0, *, storage: bool = True,
                    on_off: str = "none", start_cost_kg: float = 0.0, min_up_s: float = 0.0,
                    min_down_s: float = 0.0, ke_weight: float | None = None,
                    h2_segments: int = 8, slack_penalty: float = 1e3,
                    h2_model: str = "pwl", slack_quadratic: float = 0.0,
                    aero_lines: int = 0, ke_reserve_pu_s: float = 0.0,
                    limits: Limits | None = None, pitch_weight: float = 0.0,
                    aero_line_steps: int = 0) -> SchedulingProblem:
        """Declare the problem for a parameter set at step ``dt_s`` (s).

        ``ke_weight=None`` derives the weight from the curvature of the aerodynamic power around
        the MPPT speed at the wind where that speed is 1 pu (see :func:`ke_curvature_weight`).
        ``aero_lines=0`` bounds the aerodynamic power by its maximum over the speed range and
        the pitch (valid for upper bounds); ``aero_lines=m`` (odd, >= 3) by ``m`` lines in the
        kinetic energy at the start of the step, ``A <= sigma_j K + b_j(v)`` with fixed slopes
        and tabulated intercepts (:func:`aero_upper_lines`): the speed-dependence of Cp that the
        constant bound ignores, still with a constant constraint matrix. The lines are an
        *approximation* for the rolling schedulers, **not an upper bound**: they are evaluated
        at the start of the step while the speed moves within it (the offline optimum beats
        the 7- and 15-line "bounds" on the README wind), and made valid over each step's speed
        range (shifted by ``|sigma_j| max |dK|``) they are no tighter than the constant.
        ``aero_line_steps`` (> 0): the lines bound only the first that many steps of a horizon,
        later steps the constant maximum (their zero-slope line); 0 (default): every step. The
        speed dependence of Cp matters for the next moves, hardly for a minute ahead, and the
        rows dropped that way make the interior-point backend about twice as fast.
        ``pitch_weight`` (kg of hydrogen per pu s of curtailed energy, >= 0; default 0: no
        penalty) prices the energy shed by the pitch (module docstring): a linear cost, so the
        problem stays an LP/QP with the same constraint matrix.
        """
        if int(aero_line_steps) != aero_line_steps or aero_line_steps < 0:
            raise SchedulerError(f"aero_line_steps = {aero_line_steps!r} must be an integer >= 0")
        if not (float(pitch_weight) >= 0.0 and math.isfinite(float(pitch_weight))):
            raise SchedulerError(f"pitch_weight = {pitch_weight!r} must be finite and >= 0")
        if on_off not in ("none", "relaxed", "binary"):
            raise SchedulerError(f"on_off = {on_off!r} is not one of 'none', 'relaxed', 'binary'")
        if h2_model not in ("pwl", "quadratic"):
            raise SchedulerError(f"h2_model = {h2_model!r} is not 'pwl' or 'quadratic'")
        if h2_model == "quadratic" and on_off != "none":
            raise SchedulerError("h2_model='quadratic' needs on_off='none'")
        params = planning_params(params)
        lim = limits if limits is not None else limits_from_params(params, dt_s)
        c = rotor_constants(params)
        h2 = hydrogen_map(params, h2_segments, lim)
        loss = params.losses
        p_ref = lim.p_max_pu
        d_ref = float(dfig_power_for_ael_pu(p_ref, loss))
        g1 = 1.0 / (1.0 - loss.c1 - 2.0 * loss.c2 * d_ref)   # dd/dp at P_max
        g0 = d_ref - g1 * p_ref
        w = ke_curvature_weight(params, h2) if ke_weight is None else float(ke_weight)
        def steps(s):
            return int(math.ceil(max(float(s), 0.0) / dt_s - 1e-9))

        table = availability_table(params)
        slopes, icpt = (np.zeros(1), None) if aero_lines <= 1 else aero_upper_lines(
            params, table, int(aero_lines))

        return cls(params, lim, h2, table, bool(storage), on_off, c.M_s,
                   float(kinetic_energy_pu_s(params, c.omega_min)),
                   float(kinetic_energy_pu_s(params, c.omega_max)), g1, g0, float(start_cost_kg),
                   steps(min_up_s), steps(min_down_s), w, float(slack_penalty), h2_model,
                   quadratic_h2_fit(h2, lim), float(slack_quadratic), float(ke_reserve_pu_s),
                   float(np.mean(h2.slope)) if w > 0 else 0.0, slopes, icpt,
                   float(pitch_weight), int(aero_line_steps))

    @property
    def start_cost(self) -> float:
        """Start cost in normalised hydrogen units (``kg / h_ref``)."""
        return self.start_cost_kg / self.h2.h_ref_kg_s

    @property
    def pitch_cost(self) -> float:
        """Pitch (curtailment) cost in normalised hydrogen units per pu s (``kg / h_ref``)."""
        return self.pitch_weight / self.h2.h_ref_kg_s

    def stage_data(self, p0: float, on0: bool, omega0: float, v_mps, steps_on0: int = 10 ** 9,
                   steps_off0: int = 10 ** 9, v_tail=None) -> StageData:
        """Data of one solve from the measured state and the forecast (every transcription).

        Parameters
        ----------
        p0 : float
            Electrolyzer power in the last step (pu).
        on0 : bool
            On in the last step.
        omega0 : float
            Measured speed (pu).
        v_mps : array_like
            Forecast wind (m/s), one entry per horizon step, held over each.
        steps_on0, steps_off0 : int
            Steps the electrolyzer has been on / off (minimum up/down times).
        v_tail : array_like, optional
            Forecast beyond the transcribed steps (m/s): the far part of a two-fidelity
            horizon, modelled storage-free; it bounds the last transcribed power by
            :func:`tail_ramp_bound` (``StageData.term_hi``).
        """
        lim = self.limits
        v = np.asarray(v_mps, dtype=float)
        r, dt = lim.ramp_step_pu, lim.dt_s
        on0 = bool(on0) and p0 > 0.0
        p0 = float(p0) if on0 else 0.0
        avail = np.minimum(self.table.p_avail(v), lim.p_max_pu)
        if on0:   # exactly the first-step set of project_setpoint (no relaxation)
            lo = 0.0 if p0 <= lim.shutdown_pu + 1e-9 else max(p0 - r, lim.p_min_pu)
            hi = min(p0 + r, lim.p_max_pu)
        else:
            lo, hi = 0.0, lim.startup_pu
        n_on = max(self.min_up_steps - steps_on0, 0) if on0 else 0
        n_off = max(self.min_down_steps - steps_off0, 0) if not on0 else 0
        dyn = k_star = None
        u_bar = (avail >= lim.p_min_pu).astype(float)
        u_bar[0] = max(u_bar[0], float(on0))
        K0 = float(kinetic_energy_pu_s(self.params, omega0))
        if self.storage and self.aero_slopes.size > 1:
            # rows a_k - sigma_j K_{k-1} <= b_j(v_k); K_0 is data in the first step
            dyn = self.aero_rhs(v)                                        # (n, m)
            if 0 < self.aero_line_steps < v.size:
                tail = slice(self.aero_line_steps, None)
                j0 = int(np.argmin(np.abs(self.aero_slopes)))              # the zero slope
                dyn[tail] = np.inf
                dyn[tail, j0] = self.table.a_max(v[tail])
            dyn[0] += self.aero_slopes * K0
            dyn = dyn.ravel()
        elif self.storage:
            dyn = dt * self.table.a_max(v)
            if self.on_off == "none":
                dyn = dyn - dt * self.g0 * u_bar
            dyn[0] += K0
        k_lin = None
        if self.storage:
            k_star = kinetic_energy_pu_s(self.params, self.table.omega_mppt(v))
            k_lin = self.ke_lambda * self.table.dA_dK(v)
        pitch_const = 0.0
        if self.pitch_weight > 0:
            # the part of sum_k c_k that is data (the rest is linear in p, u and K_n)
            if self.storage:
                e = dt * float(np.sum(self.table.a_max(v))) + K0
                if self.on_off == "none":
                    e -= dt * self.g0 * float(np.sum(u_bar))
            else:
                e = dt * self.g1 * float(np.sum(avail))
            pitch_const = self.pitch_cost * e
        return StageData(on0, p0, lo, hi, p0 + r * on0, -p0, int(n_on), int(n_off), avail, dyn,
                         k_star, k_lin, K0, u_bar, pitch_const,
                         # never below what the ramp-down can reach by the last step: a QP
                         # part shorter than the full-ramp time stays feasible
                         max(tail_ramp_bound(self.table, lim, v_tail), p0 - r * v.size))


@dataclass(frozen=True)
class StageData:
    """Per-solve data of :meth:`SchedulingProblem.stage_data` (pu, pu s).

    Attributes
    ----------
    on0, p0 : bool, float
        State before the first step.
    first_lo, first_hi : float
        Range of the first step's power (ramp, start-up and shut-down allowances; no on/off
        variable).
    up0_rhs, down0_rhs : float
        Right-hand sides of the first ramp-up / ramp-down rows (on/off form).
    n_force_on, n_force_off : int
        Leading steps forced on / off by the minimum up / down times.
    avail : numpy.ndarray
        Electrolyzer-side MPPT power per step, capped at P_max.
    dyn_rhs : numpy.ndarray or None
        Right-hand side of the kinetic-energy rows (``K0`` folded into the first); with
        aerodynamic lines, of the rows ``a_k - sigma_j K_{k-1} <= b_j(v_k)`` (step-major).
    k_star : numpy.ndarray or None
        Kinetic energy at the MPPT speed per step.
    k_lin : numpy.ndarray or None
        First-order off-MPPT loss weight per step, ``lambda dA/dK(K*)`` (normalised hydrogen
        per pu s): the objective adds ``dt k_lin (K* - K)`` (>= 0 where the speed is clipped).
    K0 : float
        Measured kinetic energy (pu s).
    u_bar : numpy.ndarray or None
        On/off estimate per step (``P_avail >= P_min``) for the DFIG constant without on/off.
    pitch_const : float
        Constant part of the pitch penalty ``pitch_cost sum_k c_k`` (normalised hydrogen).
    term_hi : float
        Upper bound of the last transcribed power from the horizon's storage-free tail
        (``inf`` without a tail).
    """

    on0: bool
    p0: float
    first_lo: float
    first_hi: float
    up0_rhs: float
    down0_rhs: float
    n_force_on: int
    n_force_off: int
    avail: np.ndarray
    dyn_rhs: np.ndarray | None
    k_star: np.ndarray | None
    k_lin: np.ndarray | None = None
    K0: float = 0.0
    u_bar: np.ndarray | None = None
    pitch_const: float = 0.0
    term_hi: float = float("inf")
