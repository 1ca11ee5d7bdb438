"""Scheduler interface: setpoints, measured state, forecasts, projection and the common loop.

Every scheduler is a :class:`Scheduler` subclass implementing ``_solve(state, forecast)``;
:meth:`Scheduler.step` wraps it so that a solver exception, a non-optimal status or a time
overrun never stops the loop (the greedy setpoint is used instead, and where even that cannot
be met the safest one: the electrolyzer is switched off), and the result is always projected
onto the ramp, range and rotor-energy limits by :func:`project_setpoint`.
:meth:`Scheduler.run` steps the scheduling plant (:mod:`swse_opt.scheduling.plant`) forward.

Powers in pu of the system base ``P_base`` (the DFIG rating), speeds in pu, times in s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from ..components.losses import ael_power_from_dfig_pu, dfig_power_for_ael_pu
from ..errors import SchedulerError
from ..params import SystemParams
from .plant import kinetic_energy_pu_s, net_aero_pu, rotor_constants
from .problem import Limits, available_at_speed_pu, limits_from_params

__all__ = ["Setpoint", "PlantState", "Projection", "Scheduler", "check_forecast",
           "perfect_forecast", "persistence_forecast", "project_setpoint", "balance_limit_pu",
           "ramp_down_is_safe",
           "ACCEPTED_STATUS"]

ACCEPTED_STATUS = ("optimal", "soft", "infeasible-soft")
"""Statuses of ``_solve`` whose setpoint is used; anything else triggers the fallback.
``"soft"``: optimal, a soft constraint active later in the horizon; ``"infeasible-soft"``:
optimal, but the first step itself needs slack (an infeasible instant: the least-violation
plan is used, then projected)."""


@dataclass(frozen=True)
class Setpoint:
    """One scheduler decision, held over the next step.

    Attributes
    ----------
    p_ael_ref_pu : float
        Electrolyzer power (pu), after projection.
    p_dfig_ref_pu : float
        DFIG power that delivers it through the chain losses (pu), 0 when off.
    beta_ref_deg : float
        Minimum pitch requested for curtailment (deg); the speed limit is held on top of it.
    ael_on : bool
        Electrolyzer connected.
    mode : str
        ``"N"`` (tracking the MPPT power) or ``"E"`` (curtailing, ramp-held, off).
    status : str
        ``"optimal"``, ``"soft"``, ``"infeasible-soft"``, ``"fallback"``, ``"infeasible-safe"``.
    message : str
        Reason for a fallback / projection, empty when there is nothing to say.
    solve_time_s : float
        Wall time of ``_solve`` (s).
    """

    p_ael_ref_pu: float
    p_dfig_ref_pu: float
    beta_ref_deg: float
    ael_on: bool
    mode: str
    status: str
    message: str
    solve_time_s: float


@dataclass(frozen=True)
class PlantState:
    """Measured state at the start of a step.

    Attributes
    ----------
    t_s : float
        Time (s).
    omega_pu : float
        Rotor (generator) speed (pu).
    p_ael_pu : float
        Electrolyzer power during the last step (pu).
    ael_on : bool
        Electrolyzer connected.
    v_wind_mps : float
        Measured wind speed (m/s), held over the coming step by the scheduling plant.
    """

    t_s: float
    omega_pu: float
    p_ael_pu: float
    ael_on: bool
    v_wind_mps: float


@dataclass(frozen=True)
class Projection:
    """Result of :func:`project_setpoint`.

    Attributes
    ----------
    p_ael_pu : float
        Feasible electrolyzer power (pu).
    ael_on : bool
    feasible : bool
        False when no setpoint met every limit and the electrolyzer was tripped (p = 0).
    changed : bool
        Whether the reference was moved.
    reason : str
    """

    p_ael_pu: float
    ael_on: bool
    feasible: bool
    changed: bool
    reason: str


# --------------------------------------------------------------------------- forecasts
def check_forecast(forecast, n_required: int) -> np.ndarray:
    """Validate a forecast: 1-D finite wind speeds (m/s), at least ``n_required`` entries.

    Returns
    -------
    numpy.ndarray
        The first ``n_required`` entries as floats.

    Raises
    ------
    SchedulerError
        Naming the index of the first NaN/inf/negative value or both lengths.
    """
    fc = np.asarray(forecast, dtype=float)
    if fc.ndim != 1:
        raise SchedulerError(f"forecast must be 1-D wind speeds (m/s), got shape {fc.shape}")
    if fc.size < n_required:
        raise SchedulerError(f"forecast has {fc.size} entries, shorter than the horizon of "
                             f"{n_required} steps")
    fc = fc[:n_required]
    if (bad := np.flatnonzero(~np.isfinite(fc) | (fc < 0))).size:
        i = int(bad[0])
        raise SchedulerError(f"forecast entry {i} is {float(fc[i])!r}: wind speeds must be finite "
                             "and >= 0 m/s")
    return fc


def perfect_forecast(wind, k: int, n: int) -> np.ndarray:
    """The true wind ``wind[k : k + n]`` (m/s), the last sample held beyond the series end."""
    w = np.asarray(wind, dtype=float)
    idx = np.minimum(np.arange(k, k + n), w.size - 1)
    return w[idx]


def persistence_forecast(wind, k: int, n: int) -> np.ndarray:
    """Persistence: the measured ``wind[k]`` (m/s) held for ``n`` steps."""
    return np.full(n, float(np.asarray(wind, dtype=float)[k]))


# --------------------------------------------------------------------------- projection
def balance_limit_pu(params: SystemParams, omega_pu: float, v_mps: float, dt_s: float) -> float:
    """Largest electrolyzer power (pu) the rotor can carry for ``dt_s`` without leaving ω_B.

    Energy balance over the step with the wind held: the DFIG may draw the aerodynamic power
    (its smaller value at the present speed and at ``omega_B``, a conservative bound for the
    unimodal Cp) plus the kinetic energy above ``omega_B``: ``d_max = a + (K(ω) - K(ω_B))/dt``.
    """
    c = rotor_constants(params)
    w_lo = c.omega_min * (1.0 + 1e-6)
    a = min(net_aero_pu(params, omega_pu, v_mps), net_aero_pu(params, w_lo, v_mps))
    d_max = a + (kinetic_energy_pu_s(params, omega_pu) - kinetic_energy_pu_s(params, w_lo)) / dt_s
    return float(ael_power_from_dfig_pu(max(d_max, 0.0), params.losses))


AERO_MARGIN = 0.10
"""Fraction of the modelled aerodynamic power :func:`ramp_down_is_safe` does not count on
(turbulence within a step, pitch not at fine, drive-train and generator losses the scheduling
rotor leaves out)."""


def ramp_down_is_safe(params: SystemParams, omega_pu: float, v_mps: float, p_pu: float,
                      ramp_pu_s: float, dt_s: float) -> bool:
    """Whether a ramp-down at the limit from ``p_pu`` keeps the rotor at or above ω_B.

    The one-step :func:`balance_limit_pu` is not enough under a ramp limit: the electrolyzer
    needs ``(p - p*) / r`` steps to come down to the power ``p*`` the rotor carries, and the
    kinetic energy above ω_B must cover the deficit all the way. The descent ``p_j = p - j r``
    is simulated on the scheduling rotor (:mod:`.plant`, the wind held at ``v_mps``, the
    aerodynamic power tabulated over the speed range, the pitch shedding any surplus above
    ω_C) until the DFIG power no longer exceeds the aerodynamic power at the present speed.
    """
    c = rotor_constants(params)
    r = max(float(ramp_pu_s) * dt_s, 1e-12)
    w_grid = np.linspace(0.9 * c.omega_min, c.omega_max, 65)
    a_grid = (1.0 - AERO_MARGIN) * np.asarray(net_aero_pu(params, w_grid, v_mps), dtype=float)
    K_lo = float(kinetic_energy_pu_s(params, c.omega_min))
    K_hi = float(kinetic_energy_pu_s(params, c.omega_max))
    K = min(float(kinetic_energy_pu_s(params, omega_pu)), K_hi)
    steps = int(math.ceil(max(p_pu, 0.0) / r)) + 1
    p_j = np.maximum(p_pu - r * np.arange(steps), 0.0)
    d_j = np.asarray(dfig_power_for_ael_pu(p_j, params.losses), dtype=float)
    d_j[p_j <= 0.0] = 0.0
    for d in d_j:
        a = float(np.interp(math.sqrt(2.0 * K / c.M_s), w_grid, a_grid))
        if d <= a:
            return True
        K = min(K + dt_s * (a - d), K_hi)
        if K < K_lo:
            return False
    return True


def project_setpoint(params: SystemParams, state: PlantState, p_ref: float, dt_s: float,
                     want_on: bool | None = None, limits: Limits | None = None) -> Projection:
    """Project a power reference onto the electrolyzer's ramp, range and on/off rules.

    The feasible set for the next step is, with ``r = ramp dt``:

    * on before (``p_prev > 0``): ``[max(P_min, p_prev - r), min(P_max, p_prev + r, p_bal)]``,
      plus ``0`` if ``p_prev <= SD`` (shut-down allowance, ``limits.shutdown_pu``);
    * off before: ``0`` or ``[P_min, min(SU, P_max, p_bal)]`` (start-up allowance
      ``limits.startup_pu``, the jump 0 -> SU; afterwards eq. (14) applies);

    where ``p_bal`` is :func:`balance_limit_pu` (the rotor may not be pulled below ω_B). The
    reference is clipped into the interval; if a ramp-down at the limit from the result would
    pull the rotor below ω_B (:func:`ramp_down_is_safe`), the electrolyzer descends at the limit
    now (the lower end) -- without that reserve, a plan that holds full power while the rotor
    slows reaches an instant where only a trip is left, which at high wind leaves the rotor
    unloaded and overspeeding; a reference below ``P_min`` asks for "off" when it
    is under ``P_min / 2`` (rounding of the convex relaxation), unless ``want_on`` says. When
    neither the interval nor 0 is allowed (the wind collapsed faster than the electrolyzer may
    ramp down and the kinetic energy is spent) the electrolyzer is tripped: ``p = 0``,
    ``feasible = False``.

    Parameters
    ----------
    params : SystemParams
    state : PlantState
        Measured state (speed, wind, previous power and on/off).
    p_ref : float
        Reference electrolyzer power (pu).
    dt_s : float
        Step (s).
    want_on : bool, optional
        Explicit on/off intent (default: from ``p_ref``).
    limits : Limits, optional
        Precomputed limits (default :func:`limits_from_params` at ``dt_s``).

    Returns
    -------
    Projection
    """
    lim = limits if limits is not None else limits_from_params(params, dt_s)
    p_ref = float(p_ref) if math.isfinite(p_ref) else 0.0
    r = lim.ramp_pu_s * dt_s
    p_prev = float(state.p_ael_pu)
    was_on = bool(state.ael_on) and p_prev > 0.0
    if want_on is None:
        want_on = p_ref >= 0.5 * lim.p_min_pu and p_ref > 0.0
    tol = 1e-12
    p_bal = balance_limit_pu(params, state.omega_pu, state.v_wind_mps, dt_s)
    if was_on:
        lo, hi = max(lim.p_min_pu, p_prev - r), min(lim.p_max_pu, p_prev + r)
        can_off = p_prev <= lim.shutdown_pu + 1e-9
    else:
        lo, hi = lim.p_min_pu, min(lim.startup_pu, lim.p_max_pu)
        can_off = True
    hi_bal = min(hi, p_bal)
    interval = lo <= hi_bal + tol

    def out(p, on, ok=True, why=""):
        return Projection(float(p), bool(on), ok, abs(p - p_ref) > 1e-12 or on != want_on, why)

    if want_on:
        if interval:
            p = min(max(p_ref, lo), max(hi_bal, lo))
            why = ("" if abs(p - p_ref) <= 1e-6 else
                   f"reference {p_ref:.6g} pu clipped to [{lo:.6g}, {hi_bal:.6g}]")
            if was_on and p > lo and not ramp_down_is_safe(
                    params, state.omega_pu, state.v_wind_mps, p, lim.ramp_pu_s, dt_s):
                why = (f"ramp-down reserve: from {p:.6g} pu a descent at the ramp limit would "
                       f"pull the rotor below omega_B at {state.v_wind_mps:.3g} m/s; "
                       f"descending at the limit to {lo:.6g} pu")
                p = lo
            return out(p, True, True, why)
        if can_off:
            return out(0.0, False, True, f"cannot run: the rotor carries at most {p_bal:.4g} pu, "
                       f"below {lo:.4g} pu")
    else:
        if can_off:
            return out(0.0, False)
        if interval:
            return out(lo, True, True, f"stop deferred: ramping down to {lo:.6g} pu first "
                       f"(stop allowed from {lim.shutdown_pu:.4g} pu)")
    return out(0.0, False, False,
               f"infeasible instant: the ramp-down limit needs >= {lo:.4g} pu but the rotor "
               f"carries at most {p_bal:.4g} pu at {state.omega_pu:.4f} pu speed, "
               f"{state.v_wind_mps:.3g} m/s: electrolyzer tripped")


# --------------------------------------------------------------------------- schedulers
class Scheduler:
    """Base class of the hydrogen schedulers.

    Parameters
    ----------
    params : SystemParams
    dt_s : float
        Scheduler step (s), > 0.
    horizon_s : float, optional
        Look-ahead (s); a positive multiple of ``dt_s``. Default per scheduler.
    **options
        ``max_solve_time_s`` (s, None: no limit), ``startup_frac`` / ``shutdown_frac`` (start-up
        and shut-down allowances as fractions of P_rated; defaults ``electrolyzer.startup_frac``),
        ``delta_wind_pu_s`` (DFIG ramp limit of eq. 8, pu/s) and the subclass's own options
        (``cls.default_options()``). Unknown names raise :class:`SchedulerError`.

    Raises
    ------
    SchedulerError
        For a step or horizon that is not positive and finite, a horizon that is not a multiple
        of the step, or an unknown option, naming the value.
    """

    name = "scheduler"
    _options = {"max_solve_time_s": None, "startup_frac": None, "shutdown_frac": None,
                "delta_wind_pu_s": float("inf")}
    project = True

    def __init__(self, params: SystemParams, dt_s: float = 1.0, horizon_s: float | None = None,
                 **options):
        dt = _positive("dt_s", dt_s)
        if horizon_s is None:
            n = self._default_horizon_steps(params, dt)
        else:
            h = _positive("horizon_s", horizon_s)
            n = round(h / dt)
            if n < 1 or abs(n * dt - h) > 1e-9 * max(1.0, h):
                raise SchedulerError(f"horizon_s = {horizon_s!r} s is not a multiple of "
                                     f"dt_s = {dt_s!r} s")
        allowed = self.default_options()
        unknown = sorted(set(options) - set(allowed))
        if unknown:
            raise SchedulerError(f"{type(self).__name__}: unknown option(s) {unknown}; allowed: "
                                 f"{sorted(allowed)}")
        allowed.update(options)
        mst = allowed["max_solve_time_s"]
        if mst is not None:
            _positive("max_solve_time_s", mst)
        self.params = params
        self.dt_s = dt
        self.n_horizon = int(n)
        self.options = MappingProxyType(allowed)
        self.limits = limits_from_params(params, dt, startup_frac=allowed["startup_frac"],
                                         shutdown_frac=allowed["shutdown_frac"],
                                         delta_wind_pu_s=allowed["delta_wind_pu_s"])
        self._setup()

    @classmethod
    def default_options(cls) -> dict:
        """Every option this scheduler accepts, with its default."""
        out: dict = {}
        for klass in reversed(cls.__mro__):
            out.update(getattr(klass, "_options", {}))
        return out

    @property
    def horizon_s(self) -> float:
        """Look-ahead (s)."""
        return self.n_horizon * self.dt_s

    def _default_horizon_steps(self, params: SystemParams, dt_s: float) -> int:
        return 1

    def _setup(self) -> None:
        """Subclass hook: build solver objects once."""

    def reset(self) -> None:
        """Forget warm starts and internal memory (called at the start of :meth:`run`)."""

    def _solve(self, state: PlantState, forecast: np.ndarray) -> Setpoint:
        raise NotImplementedError

    def step(self, state: PlantState, forecast) -> Setpoint:
        """One scheduling decision: solve, fall back if needed, project.

        Parameters
        ----------
        state : PlantState
            Measured state.
        forecast : array_like
            Wind speeds (m/s) at the scheduler step, first entry = the current step; at least
            ``n_horizon`` entries.

        Returns
        -------
        Setpoint
            Always satisfies the ramp, range and on/off limits of :func:`project_setpoint`
            (except the literal ``GreedyScheduler(variant="paper")``, which is not projected).
        """
        fc = check_forecast(forecast, self.n_horizon)
        t0 = time.perf_counter()
        raw, why = None, ""
        try:
            raw = self._solve(state, fc)
        except Exception as exc:  # noqa: BLE001 - any solver failure must not stop the loop
            why = f"{self.name} failed: {type(exc).__name__}: {exc}"
        elapsed = time.perf_counter() - t0
        mst = self.options["max_solve_time_s"]
        if raw is not None and raw.status not in ACCEPTED_STATUS:
            why = f"{self.name} returned status {raw.status!r}: {raw.message}"
        elif raw is not None and mst is not None and elapsed > mst:
            why = f"{self.name} overran: {elapsed * 1e3:.3g} ms > {mst * 1e3:.3g} ms"
        status, message = (raw.status, raw.message) if raw is not None else ("", "")
        if why:
            from .greedy import greedy_reference

            p_ref, on_ref = greedy_reference(self.params, state, self.dt_s, self.limits)
            raw = Setpoint(p_ref, 0.0, 0.0, on_ref, "E", "fallback", why, elapsed)
            status, message = "fallback", why
        if not self.project:
            p, on = raw.p_ael_ref_pu, raw.ael_on
        else:
            pr = project_setpoint(self.params, state, raw.p_ael_ref_pu, self.dt_s,
                                  want_on=raw.ael_on, limits=self.limits)
            p, on = pr.p_ael_pu, pr.ael_on
            if not pr.feasible:
                status = "infeasible-safe"
            if pr.reason:
                message = f"{message}; {pr.reason}" if message else pr.reason
        p_dfig = float(dfig_power_for_ael_pu(p, self.params.losses)) if on else 0.0
        return replace(raw, p_ael_ref_pu=float(p), p_dfig_ref_pu=p_dfig, ael_on=bool(on),
                       mode=self._mode(state, p, on), status=status, message=message,
                       solve_time_s=elapsed)

    def _mode(self, state: PlantState, p: float, on: bool) -> str:
        avail = min(available_at_speed_pu(self.params, state.omega_pu), np.inf)
        lim = self.limits
        tol = self.params.supervisor.hysteresis
        tracking = on and lim.p_min_pu <= avail <= lim.p_max_pu and abs(p - avail) <= tol
        return "N" if tracking else "E"

    def run(self, wind, forecast="perfect", t_end=None, omega0=None, progress=False,
            bound=True, ael_on0=False):
        """Step the scheduling plant forward with this scheduler's setpoints.

        Parameters
        ----------
        wind : WindSeries or array_like
            True wind (m/s); an array is taken as sampled at ``dt_s`` from t = 0.
        forecast : {"perfect", "persistence"} or array_like
            Forecast source. An array of shape (T,) is a forecast *series* at ``dt_s`` (entry k
            forecasts step k); shape (T, n_horizon) gives every forecast explicitly.
        t_end : float, optional
            End time (s); default the end of the wind series.
        omega0 : float, optional
            Initial speed (pu); default the MPPT equilibrium at the first wind sample.
        progress : bool
            Show a tqdm progress bar.
        bound : bool
            Compute the clairvoyant bound (:func:`swse_opt.scheduling.bound.clairvoyant_bound`)
            for ``ScheduleResult.totals.bound_pct``.
        ael_on0 : bool
            Electrolyzer on at t = 0 at the power available at ``omega0`` (default off, p = 0).

        Returns
        -------
        ScheduleResult
        """
        return _run(self, wind, forecast, t_end, omega0, progress, bound, ael_on0)


def _wind_samples(wind, dt: float, t_end, n_extra: int):
    """True wind at t_k = t0 + k dt (k < T + n_extra, end value held) and the step count T."""
    if t_end is not None and not float(t_end) > 0:   # also refuses NaN
        raise SchedulerError(f"t_end must be a positive number of seconds, got {t_end!r}")
    if hasattr(wind, "t_s") and hasattr(wind, "at"):
        t0 = float(wind.t_s[0])
        span = (float(wind.t_s[-1]) if t_end is None else float(t_end)) - t0
        n = int(math.floor(span / dt + 1e-9))
        v = np.asarray(wind.at(t0 + dt * np.arange(n + n_extra)), dtype=float)
    else:
        arr = np.asarray(wind, dtype=float)
        if arr.ndim != 1 or arr.size < 1:
            raise SchedulerError(f"wind must be a WindSeries or a 1-D array, got shape {arr.shape}")
        if (bad := np.flatnonzero(~np.isfinite(arr) | (arr < 0))).size:
            raise SchedulerError(f"wind entry {int(bad[0])} is {float(arr[bad[0]])!r}: speeds must be "
                                 "finite and >= 0 m/s")
        t0 = 0.0
        n = arr.size if t_end is None else int(math.floor(float(t_end) / dt + 1e-9))
        v = perfect_forecast(arr, 0, n + n_extra)
    if n < 1:
        raise SchedulerError(f"the wind series is shorter than one step of {dt} s")
    return t0, n, v


def _forecaster(forecast, v_true, n_steps: int, n_h: int):
    if isinstance(forecast, str):
        if forecast == "perfect":
            return lambda k: v_true[k:k + n_h]
        if forecast == "persistence":
            return lambda k: persistence_forecast(v_true, k, n_h)
        raise SchedulerError(f"forecast = {forecast!r} is not 'perfect', 'persistence' or an array")
    arr = np.asarray(forecast, dtype=float)
    if arr.ndim == 2:
        if arr.shape[0] < n_steps:
            raise SchedulerError(f"forecast array has {arr.shape[0]} rows, fewer than the "
                                 f"{n_steps} steps")
        return lambda k: arr[k]
    if arr.ndim == 1:
        if arr.size < n_steps:
            raise SchedulerError(f"forecast series has {arr.size} entries, fewer than the "
                                 f"{n_steps} steps")
        return lambda k: perfect_forecast(arr, k, n_h)
    raise SchedulerError(f"forecast array must be 1-D or 2-D, got shape {arr.shape}")


def _run(sched: Scheduler, wind, forecast, t_end, omega0, progress, bound, ael_on0):
    from tqdm.auto import tqdm

    from ..steady.operating_point import turbine_equilibrium
    from .plant import SchedulingPlant
    from .problem import h2_rate_kg_s_of_pu
    from .result import ScheduleResult

    p, dt, n_h = sched.params, sched.dt_s, sched.n_horizon
    t0, n, v = _wind_samples(wind, dt, t_end, n_h + 1)
    fc_of = _forecaster(forecast, v, n, n_h)
    if omega0 is None:
        eq = turbine_equilibrium(p, float(v[0])) if v[0] > 0 else None
        omega0 = eq[0] if eq is not None else p.turbine.omega_B
    omega0 = float(omega0)
    p_prev = 0.0
    if ael_on0:
        p_prev = float(min(max(available_at_speed_pu(p, omega0), sched.limits.p_min_pu),
                           sched.limits.p_max_pu))
    on_prev = bool(ael_on0)
    p0, on0 = p_prev, on_prev
    plant = SchedulingPlant(p, dt, omega0)
    sched.reset()
    cols = {k: [] for k in ("t_s", "v_wind_mps", "p_ael_pu", "p_dfig_pu", "omega_pu",
                            "omega_end_pu", "beta_deg", "ael_on", "curtailed_pu_s",
                            "pitch_rate_ok", "status", "message", "solve_time_s", "mode")}
    for k in tqdm(range(n), disable=not progress, desc=sched.name, leave=False):
        t = t0 + k * dt
        state = PlantState(t, plant.omega_pu, p_prev, on_prev, float(v[k]))
        sp = sched.step(state, fc_of(k))
        w_start = plant.omega_pu
        smp = plant.step(sp.p_ael_ref_pu, sp.ael_on, float(v[k]), sp.beta_ref_deg)
        for key, val in (("t_s", t), ("v_wind_mps", v[k]), ("p_ael_pu", sp.p_ael_ref_pu),
                         ("p_dfig_pu", smp.p_dfig_pu), ("omega_pu", w_start),
                         ("omega_end_pu", smp.omega_pu), ("beta_deg", smp.beta_deg),
                         ("ael_on", sp.ael_on), ("curtailed_pu_s", smp.curtailed_pu_s),
                         ("pitch_rate_ok", smp.pitch_rate_ok), ("status", sp.status),
                         ("message", sp.message), ("solve_time_s", sp.solve_time_s),
                         ("mode", sp.mode)):
            cols[key].append(val)
        p_prev, on_prev = sp.p_ael_ref_pu, sp.ael_on
    pa = np.asarray(cols["p_ael_pu"], dtype=float)
    on = np.asarray(cols["ael_on"], dtype=bool)
    rate = np.where(on, h2_rate_kg_s_of_pu(p, np.where(on, pa, 0.0)), 0.0)
    cols["h2_kg"] = np.cumsum(rate * dt)
    res_bound = None
    if bound:
        from .bound import clairvoyant_bound

        res_bound = clairvoyant_bound(p, v[:n], dt, omega0_pu=omega0, p0_pu=p0, on0=on0,
                                      limits=sched.limits)
    return ScheduleResult(sched.name, p, dt, cols, sched.limits, p0, on0, res_bound)


def _positive(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SchedulerError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(x) or x <= 0.0:
        raise SchedulerError(f"{name} = {value!r} must be a positive, finite number of seconds")
    return x
