"""The scheduler base class: solve, fall back, project.

Every scheduler is a :class:`Scheduler` subclass implementing ``_solve(state, forecast)``;
:meth:`Scheduler.step` wraps it so that a solver exception, a non-optimal status or a time
overrun never stops the loop (the fallback reference, by default the greedy rule of
:mod:`.greedy_rule`, is used instead, and where even that cannot be met the safest one: the
electrolyzer is switched off), and the result is always projected onto the ramp, range and
rotor-energy limits by :func:`~.projection.project_setpoint`. :meth:`Scheduler.run` steps the
scheduling plant forward (:func:`~.rollout.rollout`).

Powers in pu of the system base ``P_base`` (the DFIG rating), speeds in pu, times in s.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from types import MappingProxyType

import numpy as np

from ..components.chain_losses import ael_power_from_dfig_pu, dfig_power_for_ael_pu
from ..components.rotor import kinetic_energy_pu_s
from ..errors import SchedulerError
from ..params import SystemParams
from .forecast import check_forecast
from .greedy_rule import greedy_reference
from .hydrogen_map import h2_rate_kg_s_of_pu
from .lulls import best_start_delay, bridge_hold_steps, lull_reach_steps, planned_lull_stop
from .onoff import onoff_limits
from .plant import lead_pitch, planning_params, power_pitch
from .problem import availability_table, available_at_speed_pu, limits_from_params
from .projection import project_setpoint
from .rollout import rollout
from .safety import (
    RESERVE_MARGIN,
    RESERVE_MARGIN_LOOP,
    RESERVE_Z,
    ReserveBand,
    largest_safe_power,
)
from .start_price import StartPrice, break_even_steps, stint_kg
from .types import ACCEPTED_STATUS, PlantState, Setpoint, fallback_message

__all__ = ["Scheduler", "MAX_PROBLEM_STEPS"]

#: Node limit of the optimizing schedulers (NMPC, convex, MILP): a solve over more steps than
#: this takes minutes per decision, so such a horizon is refused before anything is built.
MAX_PROBLEM_STEPS = 2000


class Scheduler:
    """Base class of the hydrogen schedulers.

    Parameters
    ----------
    params : SystemParams
    dt_s : float
        Scheduler step (s), > 0.
    horizon_s : float, optional
        Look-ahead (s); a positive multiple of ``dt_s``. Default per scheduler.
    fallback : callable, optional
        ``fallback(params, state, dt_s, limits) -> (p_ref_pu, want_on)``: the reference used
        (then projected) when ``_solve`` fails, overruns or returns a status outside
        :data:`~.types.ACCEPTED_STATUS`. Default :func:`~.greedy_rule.greedy_reference`.
    **options
        ``max_solve_time_s`` (s, None: no limit), ``startup_frac`` / ``shutdown_frac`` (start-up
        and shut-down allowances as fractions of P_rated; defaults ``electrolyzer.startup_frac``),
        ``delta_wind_pu_s`` (DFIG ramp limit of eq. 8, pu/s), ``onoff`` (an
        :class:`~.onoff.OnOffLimits`; default the parameter set's ``[electrolyzer.onoff]``),
        ``reserve_z`` (multiple of the forecast's measured error spread the ramp-down reserve
        subtracts, :class:`~.safety.ReserveBand`; default None: 0 with a perfect forecast in :meth:`run`,
        :data:`~.safety.RESERVE_Z` otherwise), ``reserve_margin`` (fraction of the aerodynamic
        power the reserve does not count on; default None: :data:`~.safety.RESERVE_MARGIN` on the
        scheduling plant, :data:`~.safety.RESERVE_MARGIN_LOOP` in the closed loop),
        ``avoid_stops`` (default True: a wish to stop is turned into P_min where the rotor
        carries it to the end of the first lull ahead, :mod:`.lulls`), ``lull_stops`` (default
        True; used by the schedulers with :attr:`plans_lull_stops`: the stop ahead of a lull
        the rotor cannot cross, :func:`~.lulls.planned_lull_stop`), ``start_cost_kg`` and
        ``cold_start_cost_kg`` (hydrogen-equivalent price of a start of the hot and of the cold
        stack, kg; default 0 and the hot value: a start is granted only when the stint it opens
        makes at least that much, :mod:`.start_price`; the cold price applies when the state's
        ``stack_hot`` is False or ``cold`` is set), ``lead_pitch`` (default True: where the state
        carries the measured pitch, the pitch request is raised so that the pitch, at its rate
        limit, can hold ``omega_C`` the step after, :func:`~.plant.lead_pitch`),
        ``start_timing`` (default True: a start allowed now waits while a later one, on the
        rotor energy banked meanwhile, makes more hydrogen over the forecast,
        :func:`~.lulls.best_start_delay`) and the subclass's own options (``cls.default_options()``). Unknown names raise
        :class:`SchedulerError`.

    Raises
    ------
    SchedulerError
        For a step or horizon that is not positive and finite, a horizon that is not a multiple
        of the step, a problem longer than ``max_problem_steps`` (:data:`MAX_PROBLEM_STEPS` for
        the NMPC, convex and MILP schedulers), or an unknown option, naming the value.
    """

    name = "scheduler"
    _options = {"max_solve_time_s": None, "startup_frac": None, "shutdown_frac": None,
                "delta_wind_pu_s": float("inf"), "onoff": None, "reserve_z": None,
                "reserve_margin": None, "avoid_stops": True, "lull_stops": True,
                "start_cost_kg": 0.0, "cold_start_cost_kg": None, "lead_pitch": True,
                "start_timing": True}
    project = True
    plans_lull_stops = False
    """Stop ahead of a lull the rotor cannot cross, timed by :func:`~.lulls.planned_lull_stop`
    (the optimizing schedulers; the greedy rule does not look ahead)."""
    max_problem_steps: int | None = None
    """Largest optimization problem (steps per solve) the scheduler builds; None: no limit."""

    def __init__(self, params: SystemParams, dt_s: float = 1.0, horizon_s: float | None = None,
                 fallback=None, **options):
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
        params = planning_params(params)
        self.params = params
        self.fallback = greedy_reference if fallback is None else fallback
        self.dt_s = dt
        self.n_horizon = int(n)
        self.options = MappingProxyType(allowed)
        self.limits = limits_from_params(params, dt, startup_frac=allowed["startup_frac"],
                                         shutdown_frac=allowed["shutdown_frac"],
                                         delta_wind_pu_s=allowed["delta_wind_pu_s"])
        self.onoff = allowed["onoff"] if allowed["onoff"] is not None else onoff_limits(params)
        n_on, n_off = self.onoff.steps(dt)
        lim = self.limits
        n_down = int(math.ceil(max(lim.p_max_pu - lim.shutdown_pu, 0.0) / lim.ramp_step_pu)) + 1
        self.reserve_steps = n_down + max(n_on, n_off) + 1
        """Forecast length (steps) the ramp-down reserve looks at (:meth:`run` supplies it)."""
        self.lull_start_steps = self.n_horizon + n_off
        """A lull starting within this many steps (the horizon plus the restart time) sets the
        bridge window of the projection and the NMPC's stop test (:mod:`.lulls`)."""
        self.lull_steps = lull_reach_steps(self.n_horizon, n_off, n_down)
        """Forecast steps the lull decision looks at (:func:`~.lulls.lull_reach_steps`)."""
        z = allowed["reserve_z"]
        self.reserve = ReserveBand(self.reserve_steps, dt, RESERVE_Z if z is None else z)
        self._last_t = None
        self._stop_in = None
        m = allowed["reserve_margin"]
        self._margin = RESERVE_MARGIN if m is None else float(m)
        self.start_price = StartPrice.of(allowed["start_cost_kg"], allowed["cold_start_cost_kg"])
        self.start_steps = self._setup_start_price()
        """Forecast steps the start price reads (:func:`~.start_price.break_even_steps` of the
        dearer start, plus one; 0 without a price)."""
        self._check_problem_size()
        self._setup()

    def _setup_start_price(self) -> int:
        """Tables of the start rule (hydrogen rate, rotor energy); its look-ahead (steps)."""
        sp = self.start_price
        h_min = self._setup_start_tables()     # the start timing's stint reads them too
        if not sp.active:
            return 0
        cost = max(sp.hot_kg, sp.cold_kg)
        return break_even_steps(cost, h_min, self.dt_s) + 1

    def _setup_start_tables(self) -> float:
        """The hydrogen table and rotor-energy constants of the stint; ``h(P_min)`` (kg/s)."""
        lim, p = self.limits, self.params
        self._h2_p = np.linspace(0.0, lim.p_max_pu, 201)
        self._h2_q = np.asarray(h2_rate_kg_s_of_pu(p, self._h2_p), dtype=float)
        h_min = float(h2_rate_kg_s_of_pu(p, lim.p_min_pu))
        # the rotor's energy reaches the stack through the chain losses (their ratio at P_min)
        self._eta_min = lim.p_min_pu / float(dfig_power_for_ael_pu(lim.p_min_pu, p.losses))
        t = p.turbine
        self._e_rotor_max = self._eta_min * float(kinetic_energy_pu_s(p, t.omega_C, t.omega_B))
        return h_min

    def _solved_steps(self) -> int:
        """Steps of the optimization problem solved each decision (default: the horizon)."""
        return self.n_horizon

    def _check_problem_size(self) -> None:
        """Refuse a problem larger than :attr:`max_problem_steps` before it is built."""
        n, cap = self._solved_steps(), self.max_problem_steps
        if cap is not None and n > cap:
            raise SchedulerError(
                f"{self.name}: horizon of {n} steps ({n * self.dt_s:g} s at dt = {self.dt_s:g} s) "
                f"exceeds the limit of {cap} steps per solve; use a larger dt or a shorter "
                "horizon")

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

    def start_run(self, forecast, closed_loop: bool = False) -> None:
        """Prepare a run: :meth:`reset`, a fresh measured wind history for the ramp-down
        reserve, its band (option ``reserve_z``; by default none for ``"perfect"``, else
        :data:`~.safety.RESERVE_Z`) and its margin (option ``reserve_margin``; by default
        :data:`~.safety.RESERVE_MARGIN_LOOP` when ``closed_loop``). Called by :meth:`run` and
        the in-the-loop runner."""
        self.reset()
        self.reserve.reset()
        self._last_t = None
        m = self.options["reserve_margin"]
        self._margin = (RESERVE_MARGIN_LOOP if closed_loop else RESERVE_MARGIN) if m is None else m
        if self.options["reserve_z"] is None:
            perfect = isinstance(forecast, str) and forecast == "perfect"
            self.reserve.z = 0.0 if perfect else RESERVE_Z

    @property
    def forecast_steps(self) -> int:
        """Forecast length (steps) to pass to :meth:`step`: the horizon, or the reserve's, the
        lull decision's and the start price's look ahead when longer (a shorter forecast is
        held at its last value)."""
        return max(self._base_forecast_steps, self.start_steps)

    @property
    def _base_forecast_steps(self) -> int:
        return max(self.n_horizon, self.reserve_steps, self.lull_steps)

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
        fc_all = np.asarray(forecast, dtype=float).ravel()
        fc_start = fc_all
        if self.start_steps > self._base_forecast_steps:
            # the start price's look-ahead is for the start rule only: the reserve, bridge and
            # lull checks read what they read without a price
            fc_all = fc_all[:self._base_forecast_steps]
        fc = check_forecast(fc_all, self.n_horizon)
        fc_all = check_forecast(fc_all, fc_all.size)
        if state.t_s != self._last_t:
            self.reserve.observe(state.v_wind_mps, fc_all)
            self._last_t = state.t_s
        t0 = time.perf_counter()
        raw, why = None, ""
        nominal = self.reserve.central(fc_all, state.v_wind_mps)
        lull_stop = self._lull_stop_due(state, nominal)
        try:
            raw = lull_stop or self._solve(state, fc)
        except Exception as exc:  # noqa: BLE001 - any solver failure must not stop the loop
            why = fallback_message(self.name, exception=exc)
        elapsed = time.perf_counter() - t0
        mst = self.options["max_solve_time_s"]
        if raw is not None and raw.status not in ACCEPTED_STATUS:
            why = fallback_message(self.name, status=raw.status, detail=raw.message)
        elif raw is not None and mst is not None and elapsed > mst:
            why = fallback_message(self.name, overrun_ms=(elapsed * 1e3, mst * 1e3))
        status, message = (raw.status, raw.message) if raw is not None else ("", "")
        if why:
            p_ref, on_ref = self.fallback(self.params, state, self.dt_s, self.limits)
            raw = Setpoint(p_ref, 0.0, 0.0, on_ref, "E", "fallback", why, elapsed)
            status, message = "fallback", why
        if (not why and lull_stop is None and (self._stop_in or 0) > 0 and not raw.ael_on
                and state.ael_on and state.p_ael_pu > 0.0):
            # a stop before the one planned for the lull ahead only starts the restart time
            # early (it ends before the wind is back): stay on at the lowest power instead
            raw = replace(raw, p_ael_ref_pu=self.limits.p_min_pu, ael_on=True)
            held = f"stop held: the lull's stop is planned in {self._stop_in} steps"
            message = f"{message}; {held}" if message else held
        if not self.project:
            p, on = raw.p_ael_ref_pu, raw.ael_on
        else:
            pr = project_setpoint(self.params, state, raw.p_ael_ref_pu, self.dt_s,
                                  want_on=raw.ael_on, limits=self.limits,
                                  forecast=nominal,
                                  reserve_winds=self.reserve.winds(fc_all, state.v_wind_mps),
                                  onoff=self.onoff, margin=self._margin,
                                  lull_start_steps=self.lull_start_steps,
                                  avoid_stops=bool(self.options["avoid_stops"])
                                  and lull_stop is None)
            p, on = pr.p_ael_pu, pr.ael_on
            if not pr.feasible:
                status = "infeasible-safe"
            if pr.reason:
                message = f"{message}; {pr.reason}" if message else pr.reason
        if on and not (state.ael_on and state.p_ael_pu > 0.0) and self.start_price.active:
            why = self._start_refused(state, float(p), fc_start)
            if why:
                p, on = 0.0, False
                message = f"{message}; {why}" if message else why
        if on and not (state.ael_on and state.p_ael_pu > 0.0) and self.project \
                and self.options["start_timing"]:
            why = self._start_deferred(state, float(p), fc_all)
            if why:
                p, on = 0.0, False
                message = f"{message}; {why}" if message else why
        p_dfig = float(dfig_power_for_ael_pu(p, self.params.losses)) if on else 0.0
        beta = raw.beta_ref_deg
        if self.project:     # below the speed limit the power-maximising pitch (generic Cp)
            beta = max(float(beta), power_pitch(self.params, state.omega_pu, state.v_wind_mps))
            if state.beta_deg is not None and self.options["lead_pitch"]:
                # the pitch started early enough to hold omega_C at its rate limit next step
                v_next = float(fc_all[1]) if fc_all.size > 1 else float(state.v_wind_mps)
                beta = lead_pitch(self.params, self.dt_s, state.omega_pu, float(state.beta_deg),
                                  float(p), bool(on), float(state.v_wind_mps), v_next, beta)
        return replace(raw, p_ael_ref_pu=float(p), p_dfig_ref_pu=p_dfig, ael_on=bool(on),
                       beta_ref_deg=beta,
                       mode=self._mode(state, p, on), status=status, message=message,
                       solve_time_s=elapsed)

    def _start_refused(self, state: PlantState, p_start: float, forecast) -> str:
        """Why a start at ``p_start`` (pu) does not pay its price (:mod:`.start_price`), or
        ``""``: the stint it opens, on the central forecast of the next :attr:`start_steps`,
        makes less hydrogen than the start's cost (cold when the state says so)."""
        cold = bool(getattr(state, "cold", False)) or getattr(state, "stack_hot", None) is False
        cost = self.start_price.cost_kg(cold)
        if cost <= 0.0:
            return ""
        gain = self.stint_kg(state, p_start, forecast, cost)
        if gain >= cost:
            return ""
        return (f"start deferred: the stint ahead makes {gain:.4g} kg < the start's price "
                f"{cost:.4g} kg ({'cold' if cold else 'hot'})")

    def stint_kg(self, state: PlantState, p_start: float, forecast,
                 target_kg: float = math.inf) -> float:
        """Hydrogen (kg) of the stint a start at ``p_start`` (pu) in ``state`` would open
        (:func:`~.start_price.stint_kg`), on the central forecast (m/s) of at most
        :attr:`start_steps` steps (the whole ``forecast`` without a price), summed up to
        ``target_kg``."""
        fc = np.asarray(forecast, dtype=float).ravel()
        n = min(fc.size, self.start_steps) if self.start_price.active else fc.size
        lim = self.limits

        def avail_of(a, b):
            return self._stint_avail(fc, state.v_wind_mps, a, b)

        return stint_kg(avail_of, p_start, lim.p_min_pu, lim.p_max_pu, lim.ramp_step_pu,
                        self._rotor_energy(state), self._e_rotor_max, self._h2_p, self._h2_q,
                        self.dt_s, target_kg, n)

    def _stint_avail(self, fc: np.ndarray, v_now: float, a: int, b: int) -> np.ndarray:
        """What the wind of forecast steps ``a .. b-1`` can give the stack (pu): the central
        forecast (the reserve band's lead of each step), the largest net aerodynamic power over
        the speeds and the pitch, less the chain losses (:mod:`.start_price`)."""
        w = check_forecast(fc[a:b], b - a)
        if self.reserve.z > 0.0:
            w = self.reserve.central(fc[:b], v_now)[a:b]
        table = availability_table(self.params)
        return np.maximum(ael_power_from_dfig_pu(np.maximum(table.a_max(w), 0.0),
                                                 self.params.losses), 0.0)

    def _rotor_energy(self, state: PlantState) -> float:
        """The rotor's usable kinetic energy (above ``omega_B``; electrolyzer side, pu s)."""
        p = self.params
        return self._eta_min * max(float(kinetic_energy_pu_s(p, state.omega_pu,
                                                            p.turbine.omega_B)), 0.0)

    def _start_deferred(self, state: PlantState, p_start: float, forecast) -> str:
        """Why a start at ``p_start`` (pu) now waits (:func:`~.lulls.best_start_delay`: a
        later start, on the rotor energy banked meanwhile, makes more hydrogen over the
        forecast), or ``""``."""
        fc = np.asarray(forecast, dtype=float).ravel()
        lim = self.limits
        n_on, n_off = self.onoff.steps(self.dt_s, cold=bool(getattr(state, "cold", False)))
        j = best_start_delay(self._stint_avail(fc, state.v_wind_mps, 0, fc.size),
                             self._rotor_energy(state), self._e_rotor_max, p_start,
                             lim.p_min_pu, lim.p_max_pu, lim.ramp_step_pu, self._h2_p,
                             self._h2_q, self.dt_s, n_off, n_off, n_on)
        if j <= 0:
            return ""
        return (f"start deferred: a start {j} steps later, on the rotor energy banked "
                "meanwhile, makes more hydrogen over the forecast")

    def _lull_stop_due(self, state: PlantState, nominal: np.ndarray) -> Setpoint | None:
        """A stop setpoint when :attr:`plans_lull_stops` and the stop the first lull ahead
        that P_min cannot cross calls for (:func:`~.lulls.planned_lull_stop`, on the nominal
        forecast) is due (now or overdue; the projection then descends at the ramp limit and
        stops from the shut-down allowance: the descent itself still makes hydrogen from the
        rotor's energy). None otherwise (the scheduler's own solve decides)."""
        self._stop_in = None
        if not (self.plans_lull_stops and self.options["lull_stops"] and state.ael_on
                and state.p_ael_pu > 0.0):
            return None
        lim = self.limits
        table = availability_table(self.params)
        avail = table.p_avail(nominal)
        if float(np.min(avail[:self.lull_start_steps])) >= lim.p_min_pu:
            return None
        n_on, n_off = self.onoff.steps(self.dt_s, cold=bool(getattr(state, "cold", False)))
        crossable = self._lull_crossable(state, nominal)
        r = lim.ramp_step_pu
        n_up = int(math.ceil(max(lim.p_max_pu - lim.startup_pu, 0.0) / r - 1e-9)) + 1
        j = planned_lull_stop(avail, lim.p_min_pu, lim.p_max_pu, self.lull_start_steps, n_off,
                              n_on, n_up, crossable)
        self._stop_in = j
        if j is None or j > 0:
            return None
        self._planned_stop()
        return Setpoint(0.0, 0.0, 0.0, False, "E", "optimal",
                        f"stop: planned {max(j, 0)} steps ahead of a lull the rotor cannot cross "
                        "(the restart time ends when the wind is back)", 0.0)

    def _lull_crossable(self, state: PlantState, winds: np.ndarray):
        """``crossable(end)``: whether the rotor carries the descent from the present power
        and then P_min (the rest of the minimum on time at least) to step ``end`` under
        ``winds`` (the bridge test of :mod:`.lulls`, on the reserve's check)."""
        lim = self.limits
        n_on = self.onoff.steps(self.dt_s, cold=bool(getattr(state, "cold", False)))[0]
        steps = int(getattr(state, "steps_in_state", 10 ** 9))
        r = lim.ramp_step_pu
        lo = max(lim.p_min_pu, state.p_ael_pu - r)

        def crossable(end):
            hold = bridge_hold_steps(lo, r, lim.shutdown_pu, n_on - steps, end)
            return largest_safe_power(self.params, state.omega_pu, lo, lo, winds, lim, hold,
                                      self._margin) is not None
        return crossable

    def _planned_stop(self) -> None:
        """Subclass hook: a lull stop replaced this step's solve (forget warm starts)."""

    def _mode(self, state: PlantState, p: float, on: bool) -> str:
        if not on:
            return "E"
        avail = min(available_at_speed_pu(self.params, state.omega_pu), np.inf)
        lim = self.limits
        tol = self.params.supervisor.hysteresis
        tracking = on and lim.p_min_pu <= avail <= lim.p_max_pu and abs(p - avail) <= tol
        return "N" if tracking else "E"

    def run(self, wind, forecast="perfect", t_end=None, omega0=None, progress=False,
            bound=True, ael_on0=False, offline=None):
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
        offline : bool or OfflineResult, optional
            ``True``: also compute the offline optimum (:func:`~.offline.offline_optimum`,
            seconds to a minute) for ``totals.pct_of_offline``; an :class:`~.offline.
            OfflineResult` of the same wind and initial state is used as it is (one for several
            schedulers). Default: not computed (NaN).

        Returns
        -------
        ScheduleResult
        """
        return rollout(self, wind, forecast, t_end, omega0, progress, bound, ael_on0, offline)


def _positive(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SchedulerError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(x) or x <= 0.0:
        raise SchedulerError(f"{name} = {value!r} must be a positive, finite number of seconds")
    return x
