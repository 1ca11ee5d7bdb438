"""The compiled annual engine: one numba kernel steps a chunk of seconds with the greedy
scheduler in the loop.

Per second the kernel does what :func:`swse_opt.annual.engine.run_chunk` does with the Python
objects, in the same order:

* the greedy decision (:func:`swse_opt.scheduling.greedy_rule.greedy_reference`: the MPPT
  power at the measured speed, the start hysteresis; :func:`_greedy_onoff`, the one on/off
  rule, kept small so that a change of the rule is a change of one function) and its safety
  projection (:func:`swse_opt.scheduling.projection.project_setpoint` as
  :class:`~swse_opt.scheduling.scheduler.Scheduler` calls it for greedy with a perfect
  forecast: ramp and range, start-up and shut-down allowances, the minimum on/off and restart
  times, stop avoidance and the bridge over the lulls ahead (:mod:`swse_opt.scheduling.lulls`),
  the minimum-on reserve and the ramp-down reserve of :mod:`swse_opt.scheduling.safety`, whose
  forward-Euler descent check and bisection are ported line by line);
* the start timing (:func:`swse_opt.scheduling.lulls.best_start_delay`, its compiled kernel
  called as it is: a start waits while a later one on the rotor energy banked meanwhile makes
  more hydrogen over the forecast);
* the requested pitch (the power-maximising pitch of :func:`~swse_opt.scheduling.plant.power_pitch`,
  raised by :func:`~swse_opt.scheduling.plant.lead_pitch` where the pitch must start early to
  hold ``omega_C`` the next second at its rate limit: :func:`_lead_pitch`), the warm-up load limit of the stack (:meth:`~.thermal.ThermalParams.load_limit_frac`), hot
  standby, the scheduling plant's step (:class:`~swse_opt.scheduling.plant.SchedulingPlant`:
  RK4 of the rotor with the analytic Cp, the pitch rate limit and the pitch holding
  ``omega_C``, solved by bisection-secant to the tolerance of the Python ``brentq``);
* the stack's current (Newton on ``n U(I, T) I = P``), voltage, Faraday efficiency and hydrogen
  at the second's temperature, the heat from the same bilinear table the Python loop uses and
  the thermal step (:func:`~.thermal.thermal_step`);
* the hourly sums :func:`swse_opt.annual.aggregate.hourly_from_sums` turns into the hourly
  columns, and the load's rainflow reversal points (:func:`rainflow_reversals`): no 1-s array
  leaves the kernel unless the 1-s trace is asked for.

Tables precomputed per parameter set (numpy, the Python functions themselves): the available
power at the measured speed on a 1e-5 pu speed grid, the power-maximising pitch and its Cp
over the tip-speed ratio (the tables of :func:`~swse_opt.scheduling.plant.power_pitch`), and
per chunk the available power per second of the wind (both availability curves). The kernel
is not bitwise the Python engine (numba's ``exp``/``pow`` and ``v**3`` differ in the last bit,
the sums of an hour are sequential instead of numpy's pairwise ones, the interpolated speed
table); ``tests/test_annual_compiled.py`` states and checks the tolerance.

Scope: the greedy scheduler (``variant="default"``) with a perfect forecast and the analytic
Cp (a parameter set without ``[turbine.cp.table]``); anything else is refused with an
:class:`~swse_opt.errors.InputError` naming the option (the Python engine runs it).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..components.chain_losses import ael_power_from_dfig_pu
from ..components.electrolyzer import M_H2, F
from ..components.rotor import rotor_constants
from ..errors import InputError
from ..memo import cached
from ..params import SystemParams
from ..scheduling.availability import availability_table, available_at_speed_pu
from ..scheduling.lulls import _best_delay
from ..scheduling.plant import (
    LEAD_PITCH_ITERATIONS,
    OMEGA_C_TOL_PU,
    _pitch_table,
    planning_params,
)
from ..scheduling.safety import _GRID, _N_SUB, _speed_grid
from ..scheduling.start_price import _gain
from .aggregate import CAUSES, SUM_COLUMNS

try:                                       # numba is a dependency; fall back to Python if absent
    from numba import njit
except ImportError:                        # pragma: no cover
    def njit(*a, **k):
        return (lambda f: f) if not a or not callable(a[0]) else a[0]

__all__ = ["KernelConsts", "KernelTables", "COMPILED_OPTIONS", "rainflow_sum", "hysteresis_mask", "kernel_consts", "compiled_support", "simulate_seconds",
           "wind_tables", "stint_avail", "N_SUMS", "STATE_FIELDS", "DETAIL_FLOAT", "DETAIL_FLAGS"]

N_SUMS = len(SUM_COLUMNS)
#: Plant state carried across chunks (:func:`simulate_seconds`'s ``state``): rotor speed (pu),
#: pitch (deg), last electrolyzer power (pu), on (0/1), steps in the on/off state, the last
#: stop a trip (0/1), stack temperature (degC), turbine parked (0/1), last stack current (A,
#: Newton's start).
STATE_FIELDS = ("omega", "beta", "p_prev", "on_prev", "dwell", "last_trip", "T", "parked",
                "I_guess")
#: Float columns of the 1-s trace (the Python engine's ``rec`` keys).
DETAIL_FLOAT = ("v", "p", "pot", "term", "T", "u", "I", "h2", "shaft", "pitch", "standby",
                "cool", "omega", "beta", "v_rotor", "beta_ref")
#: Flag columns of the 1-s trace.
DETAIL_FLAGS = ("on", "standby_on", "start", "stop", "trip", "cold")

# cause codes: index in swse_opt.annual.aggregate.CAUSES; the sums' columns by position
_C_RAMP, _C_MIN_LOAD, _C_FULL, _C_STOPPED, _C_TRIPS, _C_WARMUP, _C_RESERVE = range(7)
if CAUSES != ("ramp", "min_load", "full", "stopped", "trips", "warmup", "reserve") or \
        SUM_COLUMNS[:19] != ("v", "term", "pot", "p", "shaft_on", "pitch", "standby", "h2",
                             "starts", "stops", "trips", "cold_starts", "on", "sb", "cold", "T",
                             "T_max", "p_on", "up_on"):   # pragma: no cover - a guard
    raise ImportError("swse_opt.annual.kernel: the sums' layout differs from aggregate's")

KernelConsts = namedtuple("KernelConsts", [
    # rotor and aerodynamics
    "M", "f", "aero_k", "lam_k", "w_min", "w_max", "w_A", "w_trip", "v_cut_out_turb",
    "pitch_min", "pitch_max", "pitch_rate", "cp", "w_max_tol", "lead_pitch", "lead_iters",
    # losses (planning quadratic)
    "c0", "c1", "c2",
    # limits
    "r", "p_min", "p_max", "p_rated", "su", "sd", "n_on", "n_off", "lull_start", "n_fc",
    "n_res", "margin", "restart_margin", "avoid_stops",
    # the start price (swse_opt.scheduling.start_price)
    "price_hot", "price_cold", "start_steps", "eta_min", "e_rot_max", "n_ahead",
    # the start timing (swse_opt.scheduling.lulls.best_start_delay)
    "start_timing",
    # tables: grids (the arrays are in KernelTables)
    "lam0", "dlam", "w_tab0", "w_tab_dw", "wg_lo", "wg_dw", "i_amin", "d_min",
    # stack
    "n_cells", "A_cell", "paper_model", "E_rev", "R_int", "U_rev", "r1", "r2", "s", "t1", "t2",
    "t3", "f1", "f2", "T_e", "T_ref", "du_deg", "h2_per_A", "P_base",
    # thermal
    "C_t", "R_t", "T_set", "band", "T_cw", "Q_cool_max", "T_cold", "load_frac_cold", "T_hot",
    "heat_p0", "heat_dp", "heat_T0", "heat_dT",
    # standby
    "standby", "p_sb", "d_sb",
])
KernelConsts.__doc__ = """The kernel's scalars (SI and pu as named in the fields), as one
(numba-typed) named tuple (no arrays: passing it costs no reference counting)."""

KernelTables = namedtuple("KernelTables", ["lam_tab", "pitch_tab", "cpmax_tab", "avail_w_tab",
                                           "wg", "heat_q", "h2_p", "h2_q"])
KernelTables.__doc__ = """The kernel's tables: the power-maximising pitch and its Cp over the
tip-speed ratio (:func:`~swse_opt.scheduling.plant.power_pitch`), the available power on the
speed grid, the reserve's speed grid, the stack heat table and the start price's hydrogen rate
over the power."""


# ------------------------------------------------------------------------------- support


#: Scheduler options the compiled engine implements (read from the scheduler object).
COMPILED_OPTIONS = ("start_cost_kg", "cold_start_cost_kg", "avoid_stops", "startup_frac",
                    "shutdown_frac", "restart_margin_pu", "reserve_margin", "lead_pitch",
                    "start_timing")


def compiled_support(params: SystemParams, scheduler: str, forecast: str,
                     options: dict | None = None) -> None:
    """Raise :class:`InputError` when the compiled engine does not implement the run.

    Parameters
    ----------
    params : SystemParams
    scheduler : str
        Only ``greedy``.
    forecast : str
        Only ``perfect``.
    options : dict, optional
        Scheduler options: only :data:`COMPILED_OPTIONS`.
    """
    other = sorted(set(options or {}) - set(COMPILED_OPTIONS))
    if other:
        raise InputError(f"engine 'compiled' does not implement the scheduler option(s) "
                         f"{other} (it does {', '.join(COMPILED_OPTIONS)}); use engine "
                         "'python'")
    if scheduler != "greedy":
        raise InputError(f"engine 'compiled' runs the greedy scheduler only, not {scheduler!r}; "
                         "use engine 'python'")
    if forecast != "perfect":
        raise InputError(f"engine 'compiled' runs the perfect forecast only, not {forecast!r}; "
                         "use engine 'python'")
    if params.turbine.cp.table is not None:
        raise InputError(f"engine 'compiled': parameter set {params.name!r} reads Cp from "
                         "[turbine.cp.table], the kernel has the analytic Cp only; use engine "
                         "'python'")


def _speed_table(params: SystemParams):
    """Available electrolyzer power (pu) at the measured speed on a 1e-5 pu grid, 0-2 pu
    (:func:`~swse_opt.scheduling.availability.available_at_speed_pu`)."""
    w = np.linspace(0.0, 2.0, 200001)
    return w, np.asarray(available_at_speed_pu(params, w), dtype=float)


def kernel_consts(params: SystemParams, sched, th, sm, standby: bool
                  ) -> tuple[KernelConsts, KernelTables]:
    """The kernel's constants and tables of a parameter set, a (started) greedy scheduler, the
    stack's thermal parameters ``th`` and :class:`~.thermal.StackModel` ``sm``."""
    pp = planning_params(params)
    c = rotor_constants(pp)
    t = pp.turbine
    cpc = t.cp
    lim = sched.limits
    n_on, n_off = sched.onoff.steps(1.0)
    lam_tab, pitch_tab, cpmax_tab = cached(pp, "power_pitch", _pitch_table, on=(pp.turbine,))
    w_tab, a_tab = cached(pp, "annual_speed_table", _speed_table)
    wg = _speed_grid(pp)
    e = pp.electrolyzer
    u = e.ulleberg
    heat = sm.heat_table(1.05 * lim.p_rated_pu * pp.P_base)

    p_sb = pp.electrolyzer.onoff.standby_frac * lim.p_rated_pu
    loss = pp.losses
    v_out = getattr(t, "v_cut_out", None)
    margin = params.supervisor.hysteresis if sched.options["restart_margin_pu"] is None \
        else float(sched.options["restart_margin_pu"])
    price = sched.start_price
    h2_p = np.asarray(getattr(sched, "_h2_p", np.array([0.0, 1.0])), dtype=float)
    h2_q = np.asarray(getattr(sched, "_h2_q", np.zeros(2)), dtype=float)
    tables = KernelTables(lam_tab, pitch_tab, cpmax_tab, a_tab, wg,
                          np.ascontiguousarray(heat.q, dtype=float), h2_p, h2_q)
    return KernelConsts(
        M=c.M_s, f=c.f_pu, aero_k=c.aero_k, lam_k=c.lam_per_omega_v, w_min=c.omega_min,
        w_max=c.omega_max, w_A=t.omega_A, w_trip=pp.protection.omega_trip,
        v_cut_out_turb=math.inf if v_out is None else float(v_out),
        pitch_min=float(t.pitch_min), pitch_max=float(t.pitch_max),
        pitch_rate=float(t.pitch_rate_max), w_max_tol=float(OMEGA_C_TOL_PU),
        lead_pitch=bool(sched.options["lead_pitch"]), lead_iters=int(LEAD_PITCH_ITERATIONS),
        cp=(cpc.c1, cpc.c2, cpc.c3, cpc.c4, cpc.c5, cpc.c6, cpc.c7, cpc.c8, cpc.c9, cpc.c10,
            cpc.x),
        c0=loss.c0, c1=loss.c1, c2=loss.c2,
        r=lim.ramp_step_pu, p_min=lim.p_min_pu, p_max=lim.p_max_pu, p_rated=lim.p_rated_pu,
        su=lim.startup_pu, sd=lim.shutdown_pu, n_on=int(n_on), n_off=int(n_off),
        lull_start=int(sched.lull_start_steps), n_fc=int(sched._base_forecast_steps),
        n_res=int(sched.reserve_steps), margin=float(sched._margin),
        restart_margin=float(margin), avoid_stops=bool(sched.options["avoid_stops"]),
        price_hot=float(price.hot_kg), price_cold=float(price.cold_kg),
        start_steps=int(sched.start_steps), eta_min=float(getattr(sched, "_eta_min", 0.0)),
        e_rot_max=float(getattr(sched, "_e_rotor_max", 0.0)),
        n_ahead=int(max(sched._base_forecast_steps, sched.start_steps)),
        start_timing=bool(sched.options["start_timing"]),
        lam0=float(lam_tab[0]), dlam=float(lam_tab[1] - lam_tab[0]), w_tab0=float(w_tab[0]),
        w_tab_dw=float(w_tab[1] - w_tab[0]), wg_lo=float(wg[0]),
        wg_dw=float((wg[-1] - wg[0]) / (_GRID - 1)),
        i_amin=int(max(math.floor((c.omega_min * math.sqrt(1.0 - 1e-9) - wg[0])
                                  / ((wg[-1] - wg[0]) / (_GRID - 1))) - 1, 0)),
        d_min=float(_dfig_of(lim.p_min_pu, loss.c0, loss.c1, loss.c2)),
        n_cells=float(e.n_cells), A_cell=float(e.A_cell), paper_model=e.model == "paper",
        E_rev=float(getattr(e, "E_rev", 0.0)), R_int=float(getattr(e, "R_int", 0.0)),
        U_rev=u.U_rev, r1=u.r1, r2=u.r2, s=u.s, t1=u.t1, t2=u.t2, t3=u.t3, f1=u.f1, f2=u.f2,
        T_e=float(e.T), T_ref=float(sm._T_ref), du_deg=float(sm.du_deg_V),
        h2_per_A=float(e.n_cells) * (M_H2 / (2.0 * F)), P_base=float(pp.P_base),
        C_t=th.C_t_J_per_K, R_t=th.R_t_K_per_W, T_set=th.T_set_C, band=th.band_K,
        T_cw=th.T_cw_C, Q_cool_max=th.Q_cool_max_W, T_cold=th.T_cold_C,
        load_frac_cold=th.load_frac_cold, T_hot=th.T_hot_C,
        heat_p0=heat.p0, heat_dp=heat.dp,
        heat_T0=heat.T0, heat_dT=heat.dT,
        standby=bool(standby), p_sb=float(p_sb),
        d_sb=float(_dfig_of(p_sb, loss.c0, loss.c1, loss.c2))), tables


def wind_tables(params: SystemParams, v) -> np.ndarray:
    """Available electrolyzer power (pu) of the lull rule at each wind ``v`` (m/s): the
    :class:`~swse_opt.scheduling.availability.AvailabilityTable` the projection reads."""
    return np.asarray(availability_table(planning_params(params)).p_avail(v), dtype=float)


def stint_avail(params: SystemParams, v) -> np.ndarray:
    """What the wind ``v`` (m/s) can give the stack in the start price's stint (pu): the
    largest net aerodynamic power over the speeds and the pitch less the chain losses, as
    :meth:`swse_opt.scheduling.scheduler.Scheduler.stint_kg` reads it."""
    pp = planning_params(params)
    a = availability_table(pp).a_max(v)
    return np.maximum(np.asarray(ael_power_from_dfig_pu(np.maximum(a, 0.0), pp.losses),
                                 dtype=float), 0.0)


# ------------------------------------------------------------------------ scalar physics


@njit(cache=True, nogil=True)
def _dfig_of(p_ael, c0, c1, c2):
    """:func:`~swse_opt.components.losses.dfig_power_for_ael_pu` (pu)."""
    b = 1.0 - c1
    rhs = c0 + p_ael
    if c2 == 0.0:
        return rhs / b
    return (b - math.sqrt(b * b - 4.0 * c2 * rhs)) / (2.0 * c2)


@njit(cache=True, nogil=True)
def _cp(lam, b, cp):
    """:func:`~swse_opt.components.turbine.cp_formula_scalar`."""
    c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, x = cp
    lam_c = lam if lam > 0.0 else 0.0
    den = lam_c + c9 * b
    inv_li = 1.0 / (den if den > 0.1 else 0.1) - c10 / (b ** 3 + 1.0)
    li = 1.0 / inv_li
    bx = b ** x if c5 != 0.0 else 0.0
    raw = (c1 * (c2 * inv_li - c3 * b - c4 * li * b - c5 * bx - c6) * math.exp(-c7 * inv_li)
           + c8 * lam_c)
    s = lam_c / 2.0
    if b == 0.0:
        cq0 = 0.0
    else:
        bb = min(max(b, 0.0), 90.0)
        xx = 2.0 * bb * math.pi / 180.0
        cq0 = 0.0 if xx == 0.0 else 0.5 * 0.05 * math.sin(xx)
    if not s < 1.0:
        return raw
    w = s * s * (3.0 - 2.0 * s)
    return w * raw + (1.0 - w) * lam_c * cq0


@njit(cache=True, nogil=True)
def _net_aero(k, w, v, b):
    """:func:`~swse_opt.components.rotor.net_aero_pu` (pu)."""
    vv = v if v > 0.1 else 0.1
    return k.aero_k * (v * v * v) * _cp(k.lam_k * w / vv, b, k.cp) - k.f * (w * w)


@njit(cache=True, nogil=True)
def _accel(k, w, v, b, d):
    """dω/dt (pu/s) of the power form, the speed floored at 0.05 pu."""
    return (_net_aero(k, w, v, b) - d) / (k.M * (w if w > 0.05 else 0.05))


@njit(cache=True, nogil=True)
def _rk4(k, w, v, b, d, h, n):
    """:func:`~swse_opt.scheduling.plant.rotor_step`: ``n`` RK4 steps of ``h`` (s)."""
    for _ in range(n):
        k1 = _accel(k, w, v, b, d)
        k2 = _accel(k, w + 0.5 * h * k1, v, b, d)
        k3 = _accel(k, w + 0.5 * h * k2, v, b, d)
        k4 = _accel(k, w + h * k3, v, b, d)
        w = w + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        w = w if w > 0.05 else 0.05
    return w


@njit(cache=True, nogil=True)
def _curtail_pitch(k, w, v, d):
    """:func:`~swse_opt.components.rotor.curtail_pitch`: the pitch holding ``w`` at DFIG power
    ``d`` (Brent's method to 1e-9 deg, the Python ``brentq`` tolerance)."""
    lo = max(k.pitch_min, 0.0)
    flo = _net_aero(k, w, v, lo) - d
    if flo <= 0.0:
        return lo
    hi = k.pitch_max
    fhi = _net_aero(k, w, v, hi) - d
    if fhi >= 0.0:
        return hi
    # Brent (Numerical Recipes' zbrent), xtol 1e-9
    a, b, fa, fb = lo, hi, flo, fhi
    c, fc = b, fb
    dd = e = b - a
    for _ in range(200):
        if (fb > 0.0 and fc > 0.0) or (fb < 0.0 and fc < 0.0):
            c, fc = a, fa
            dd = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol1 = 2.0 * 2.2e-16 * abs(b) + 0.5e-9
        xm = 0.5 * (c - b)
        if abs(xm) <= tol1 or fb == 0.0:
            return b
        if abs(e) >= tol1 and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p = 2.0 * xm * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            p = abs(p)
            if 2.0 * p < min(3.0 * xm * q - abs(tol1 * q), abs(e * q)):
                e = dd
                dd = p / q
            else:
                dd = xm
                e = dd
        else:
            dd = xm
            e = dd
        a, fa = b, fb
        if abs(dd) > tol1:
            b += dd
        else:
            b += tol1 if xm > 0.0 else -tol1
        fb = _net_aero(k, w, v, b) - d
    return b


@njit(cache=True, nogil=True)
def _plant_step(k, w, beta, p_dfig, v, beta_ref):
    """:meth:`~swse_opt.scheduling.plant.SchedulingPlant.step` (dt = 1 s, 4 substeps):
    ``(omega, beta_used, curtailed_pu_s, pitch_rate_ok)``."""
    reach = k.pitch_rate
    b_lo = max(beta - reach, k.pitch_min, 0.0)
    b_hi = min(beta + reach, k.pitch_max)
    beta_base = min(max(beta_ref, b_lo), max(b_hi, b_lo))
    h = 0.25
    hold = False
    beta_hold = 0.0
    curtailed = 0.0
    limited = False
    rate_ok = True
    beta_used = beta_base
    for _ in range(4):
        b = beta_hold if hold else beta_base
        w_new = _rk4(k, w, v, b, p_dfig, h, 1)
        if w_new > k.w_max and not hold:
            need = max(_curtail_pitch(k, k.w_max, v, p_dfig), beta_base)
            beta_hold = min(need, b_hi)
            hold = True
            limited = need > b_hi + 1e-9
            if limited:
                w_new = _rk4(k, w, v, beta_hold, p_dfig, h, 1)
        if w_new > k.w_max and not limited:
            de = 0.5 * k.M * (w_new * w_new - k.w_max * k.w_max)
            curtailed += de if de > 0.0 else 0.0
            w_new = k.w_max
        elif w_new > k.w_max + k.w_max_tol:
            rate_ok = False
        beta_used = beta_hold if hold else b
        w = w_new
    if beta_base > 0.0:
        de = _net_aero(k, w, v, 0.0) - _net_aero(k, w, v, beta_base)
        curtailed += h * 4 * (de if de > 0.0 else 0.0)
    return w, beta_used, curtailed, rate_ok


@njit(cache=True, nogil=True)
def _lead_ok(k, w, beta, p_dfig, v, v_next, b):
    """This step at request ``b`` and the next at the most reachable pitch keep omega_C."""
    w1, b1, _, ok = _plant_step(k, w, beta, p_dfig, v, b)
    if not ok:
        return False
    return _plant_step(k, w1, b1, p_dfig, v_next, b1 + k.pitch_rate)[3]


@njit(cache=True, nogil=True)
def _lead_pitch(k, w, beta, p_dfig, v, v_next, beta_req):
    """:func:`~swse_opt.scheduling.plant.lead_pitch` (dt = 1 s, 4 substeps)."""
    reach = k.pitch_rate
    b_lo = max(beta - reach, k.pitch_min, 0.0)
    w1 = _rk4(k, w, v, max(beta_req, b_lo), p_dfig, 0.25, 4)
    w2 = _rk4(k, w1, v_next, 0.0, p_dfig, 0.25, 4)
    if max(w1, w2) < k.w_max - 1e-6:
        return beta_req
    lo = beta_req
    if _lead_ok(k, w, beta, p_dfig, v, v_next, lo):
        return lo
    hi = min(beta + reach, k.pitch_max)
    if hi <= lo or not _lead_ok(k, w, beta, p_dfig, v, v_next, hi):
        return max(lo, hi)
    for _ in range(k.lead_iters):
        mid = 0.5 * (lo + hi)
        if _lead_ok(k, w, beta, p_dfig, v, v_next, mid):
            hi = mid
        else:
            lo = mid
    return hi


@njit(cache=True, nogil=True)
def _interp_u(x, x0, dx, xp, fp):
    """``np.interp(x, xp, fp)`` on a uniform grid ``xp`` (start ``x0``, step ``dx``): the
    interval found from the step and corrected against ``xp``, numpy's formula in it."""
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    j = int((x - x0) / dx)
    if j > n - 2:
        j = n - 2
    while j > 0 and xp[j] > x:
        j -= 1
    while j < n - 2 and xp[j + 1] <= x:
        j += 1
    if xp[j] == x:
        return fp[j]
    return (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (x - xp[j]) + fp[j]


@njit(cache=True, nogil=True)
def _power_pitch(k, lam_tab, pitch_tab, w, v):
    """:func:`~swse_opt.scheduling.plant.power_pitch` (deg)."""
    vv = v if v > 0.1 else 0.1
    return _interp_u(k.lam_k * w / vv, k.lam0, k.dlam, lam_tab, pitch_tab)


@njit(cache=True, nogil=True)
def _avail_speed(k, tab, w):
    """:func:`~swse_opt.scheduling.availability.available_at_speed_pu` from the speed table
    ``tab``."""
    x = (w - k.w_tab0) / k.w_tab_dw
    n = tab.shape[0]
    if x <= 0.0:
        return tab[0]
    if x >= n - 1:
        return tab[n - 1]
    i = int(x)
    f = x - i
    return tab[i] + f * (tab[i + 1] - tab[i])


@njit(cache=True, nogil=True)
def _row(k, wg, lam_tab, cpmax_tab, v, out):
    """One row of :func:`swse_opt.scheduling.safety._rows_of` (net aero less the margin on
    the speed grid ``wg`` at the power-maximising pitch) for wind ``v`` (m/s), and in
    ``out[_GRID]`` its smallest value from the grid interval holding the trip floor on."""
    vv = v if v > 0.1 else 0.1
    v3 = v * v * v
    a_min = np.inf
    for i in range(_GRID):
        w = wg[i]
        cp = _interp_u(k.lam_k * w / vv, k.lam0, k.dlam, lam_tab, cpmax_tab)
        a = k.aero_k * v3 * cp - k.f * w * w
        out[i] = a - k.margin * (a if a > 0.0 else 0.0)
        if i >= k.i_amin and out[i] < a_min:
            a_min = out[i]
    out[_GRID] = a_min     # the smallest value a rotor above the trip floor meets


# --------------------------------------------------------------------------- the reserve


@njit(cache=True, nogil=True)
def _n_down(k, p):
    """Steps of the descent from ``p`` to the shut-down allowance, the first included."""
    r = k.r if k.r > 1e-12 else 1e-12
    x = p - k.sd
    return int(math.ceil((x if x > 0.0 else 0.0) / r - 1e-12)) + 1


@njit(cache=True, nogil=True)
def _descent_ok(k, w0, p, hold, rows, base, n_win, R):
    """:func:`swse_opt.scheduling.safety.descent_is_safe` (its ``_simulate``) on the rows of
    the forecast seconds ``base .. base + n_win - 1`` (ring buffer of ``R`` rows, a power of
    two; the last held beyond)."""
    if p <= 0.0:
        return True
    n = _n_down(k, p)
    if hold > n:
        n = hold
    if n < 1:
        n = 1
    M = k.M
    w_c = w0 if w0 < k.w_max else k.w_max
    K = 0.5 * M * w_c ** 2
    K_lo = 0.5 * M * k.w_min ** 2 * (1.0 - 1e-9)
    K_hi = 0.5 * M * k.w_max ** 2
    # the most the steps can lower K: a step at DFIG power d over a wind whose row's smallest
    # value above the trip floor is a_min takes at most max(d - a_min, 0) (pu s); once K less
    # what the remaining steps can take stays above the floor the descent is safe (exact up to
    # the 1e-9 K_hi allowance for rounding): the remaining steps are not simulated
    total = 0.0
    for j in range(n):
        pj = p - k.r * j
        d = _dfig_of(pj, k.c0, k.c1, k.c2) if pj > k.p_min else k.d_min
        drop = d - rows[(base + (j if j < n_win else n_win - 1)) & (R - 1), _GRID]
        if drop > 0.0:
            total += drop
    safe = K_lo + 1e-9 * K_hi
    if K - total >= safe:
        return True
    h = 1.0 / _N_SUB
    g_last = _GRID - 1
    two_over_m = 2.0 / M
    inv_dw = 1.0 / k.wg_dw
    for j in range(n):
        pj = p - k.r * j
        d = _dfig_of(pj, k.c0, k.c1, k.c2) if pj > k.p_min else k.d_min
        jj = j if j < n_win else n_win - 1
        ri = (base + jj) & (R - 1)
        for _ in range(_N_SUB):
            w = math.sqrt(K * two_over_m) if K > 0.0 else 0.0
            x = (w - k.wg_lo) * inv_dw
            if x <= 0.0:
                a = rows[ri, 0]
            elif x >= g_last:
                a = rows[ri, g_last]
            else:
                i = int(x)
                f = x - i
                a = rows[ri, i] + f * (rows[ri, i + 1] - rows[ri, i])
            K = K + h * (a - d)
            if K > K_hi:
                K = K_hi
        if K < K_lo:
            return False
        drop = d - rows[ri, _GRID]
        if drop > 0.0:
            total -= drop
        if K - total >= safe:
            return True
    return True


@njit(cache=True, nogil=True)
def _largest(k, w0, lo, hi, hold, rows, base, n_win, R):
    """:func:`swse_opt.scheduling.safety.largest_safe_power`: ``(found, p)``."""
    if _descent_ok(k, w0, hi, hold, rows, base, n_win, R):
        return True, hi
    if not _descent_ok(k, w0, lo, hold, rows, base, n_win, R):
        return False, lo
    a, b = lo, hi
    while b - a > 1e-4:
        m = 0.5 * (a + b)
        if _descent_ok(k, w0, m, hold, rows, base, n_win, R):
            a = m
        else:
            b = m
    return True, a


@njit(cache=True, nogil=True)
def _bridge_hold(k, p, n_on_left, n_lull):
    """:func:`swse_opt.scheduling.lulls.bridge_hold_steps`."""
    n = _n_down(k, p)
    if n_on_left > n:
        n = n_on_left
    if n_lull > n:
        n = n_lull
    return n


@njit(cache=True, nogil=True)
def _lull_window(pav, t0, n, p_min, start_within):
    """:func:`swse_opt.scheduling.lulls.lull_window_steps` of ``pav[t0:t0 + n]``: ``(end, s)``
    (end 0: no lull starting within ``start_within``), indices relative to ``t0``."""
    s = -1
    m = start_within if start_within < n else n
    for i in range(m if m > 0 else 0):
        if pav[t0 + i] < p_min:
            s = i
            break
    if s < 0:
        return 0, -1
    acc = 0.0
    for i in range(s, n):
        acc += pav[t0 + i] - p_min
        if acc >= -1e-12:
            return i + 1, s
    return n, s


@njit(cache=True, nogil=True)
def _crossed_lulls(k, w0, lo0, n_on_left, pav, base, n_fc, rows, R):
    """:func:`swse_opt.scheduling.lulls.crossed_lulls` with the projection's ``crossable``:
    ``(n_bridge, blocked_end)`` (-1: none blocked)."""
    n = 0
    t = 0
    lim = k.lull_start if k.lull_start < n_fc else n_fc
    while t < lim:
        e, _s = _lull_window(pav, base + t, n_fc - t, k.p_min, k.lull_start - t)
        if e == 0:
            break
        end = t + e
        hold = _bridge_hold(k, lo0, n_on_left, end)
        if not _descent_ok(k, w0, lo0, hold, rows, base, n_fc, R):
            return n, end
        n = end
        t = end
    return n, -1


@njit(cache=True, nogil=True)
def _greedy_onoff(k, avail, p_prev, on_prev):
    """The greedy rule (:func:`swse_opt.scheduling.greedy_rule.greedy_reference`) at the
    available power ``avail`` (pu, capped at P_max): ``(p_ref, want_on)``."""
    was_on = on_prev and p_prev > 0.0
    if was_on and avail >= k.p_min:
        return avail, True
    if not was_on and avail >= k.p_min + k.restart_margin:
        return (avail if avail < k.su else k.su), True
    return 0.0, False


@njit(cache=True, nogil=True)
def _start_pays(k, h2_p, h2_q, sav, base, p_start, w, T):
    """The start price (:meth:`swse_opt.scheduling.scheduler.Scheduler._start_refused`):
    whether the stint a start at ``p_start`` opens makes the start's price, the cold one when
    the stack is below ``T_hot`` (:func:`swse_opt.scheduling.start_price._gain`, the rule's own
    compiled kernel, on what the wind of the next ``start_steps`` seconds can give, ``sav``)."""
    cost = k.price_cold if T < k.T_hot else k.price_hot
    if cost <= 0.0:
        return True
    de = 0.5 * k.M * (w * w - k.w_min * k.w_min)
    e0 = k.eta_min * (de if de > 0.0 else 0.0)
    if e0 > k.e_rot_max:
        e0 = k.e_rot_max
    gain = _gain(sav[base:base + k.start_steps], p_start, e0, 0.0, True, k.p_min, k.p_max,
                 k.r, k.e_rot_max, h2_p, h2_q, 1.0, cost)[0]
    return gain >= cost


@njit(cache=True, nogil=True)
def _one_step_ok(k, beta, w0, v0, p):
    """:func:`swse_opt.scheduling.projection._one_step_ok` at the power-maximising pitch
    ``beta``."""
    d = _dfig_of(p, k.c0, k.c1, k.c2)
    return _rk4(k, w0, v0, beta, d, 0.25, 4) >= k.w_min - 1e-9


@njit(cache=True, nogil=True)
def _project(k, p_ref, want_on, w0, v0, beta, p_prev, on_prev, steps, rows, base, pav, R):
    """:func:`swse_opt.scheduling.projection.project_setpoint` as greedy calls it (perfect
    forecast: the nominal and reserve winds are the coming seconds; ``beta`` the
    power-maximising pitch): ``(p, on, feasible)``."""
    n_fc, n_res = k.n_fc, k.n_res
    r = k.r
    was_on = on_prev and p_prev > 0.0
    danger = w0 >= k.w_trip or w0 <= k.w_A or v0 >= k.v_cut_out_turb
    if not was_on:
        if not want_on or danger:
            return 0.0, False, True
        if steps < k.n_off:
            return 0.0, False, True
        lo = k.p_min
        hi = k.su if k.su < k.p_max else k.p_max
        p = min(max(p_ref, lo), hi)
        ok, ps = _largest(k, w0, lo, p, k.n_on, rows, base, n_fc, R)
        if not ok:
            return 0.0, False, True
        # the reserve check of ps (its plain descent under the reserve winds, here the same
        # coming seconds) is the first steps of the check ps just passed: it passes
        return ps, True, True
    lo = max(k.p_min, p_prev - r)
    hi = min(k.p_max, p_prev + r)
    at_sd = p_prev <= k.sd + 1e-9
    if danger:
        return 0.0, False, True
    n_on_left = k.n_on - steps
    n_lull, n_avoid = 0, 0
    # a check passed at a power with at least its descent's steps under the coming seconds'
    # winds contains the reserve's plain descent from it (and a check of fewer steps): the
    # later checks of that power pass and are not simulated again (the same arithmetic)
    lo_ok = False
    if k.lull_start > 0:
        n_lull, blocked_end = _crossed_lulls(k, w0, lo, n_on_left, pav, base, n_fc, rows, R)
        n_avoid = n_lull if blocked_end < 0 else blocked_end
        lo_ok = n_lull > 0
    if k.avoid_stops and not want_on and _descent_ok(
            k, w0, lo, _bridge_hold(k, lo, n_on_left, n_avoid), rows, base, n_fc, R):
        want_on, p_ref = True, lo
        lo_ok = True
    if not want_on and at_sd and steps >= k.n_on:
        return 0.0, False, True
    p = min(max(p_ref if want_on else lo, lo), hi)
    p_ok = lo_ok and p == lo
    if want_on and p > lo:
        ok, ps = _largest(k, w0, lo, p, _bridge_hold(k, p, n_on_left, n_lull), rows, base,
                          n_fc, R)
        if ok and ps < p - 1e-12:
            p = ps
        p_ok = ok and ps == p      # the bridge's hold covers the rest of the minimum on time
    if n_on_left > 0 and p > lo and not p_ok:
        ok, pn = _largest(k, w0, lo, p, n_on_left, rows, base, n_fc, R)
        if not ok:
            pn = lo
        if pn < p - 1e-12:
            p = pn
        p_ok = (ok and pn == p) or (p == lo and lo_ok)
    if p_ok:
        return p, True, True
    ok, ps = _largest(k, w0, lo, p, 0, rows, base, n_res, R)
    if ok:
        return ps, True, True
    if at_sd and not _one_step_ok(k, beta, w0, v0, lo):
        return 0.0, False, True
    if _one_step_ok(k, beta, w0, v0, lo):
        return lo, True, True
    return lo, True, False


# ---------------------------------------------------------------------------------- stack


@njit(cache=True, nogil=True)
def _ull(k, j, T):
    return k.U_rev + (k.r1 + k.r2 * T) * j + k.s * math.log10(1.0 + (k.t1 + k.t2 / T
                                                                     + k.t3 / (T * T)) * j)


@njit(cache=True, nogil=True)
def _u_cell(k, I, T_C):
    """:meth:`~.thermal.StackModel.cell_voltage_V` (V)."""
    I = I if I > 0.0 else 0.0
    j = I / k.A_cell
    T = min(max(T_C, 10.0), 90.0)
    if k.paper_model:
        u = (k.E_rev + k.R_int * I) / k.n_cells + _ull(k, j, T) - _ull(k, j, k.T_ref)
    else:
        u = _ull(k, j, T)
    return u + k.du_deg


@njit(cache=True, nogil=True)
def _ull_slope(k, j, T):
    """d/dj of Ulleberg's cell voltage (V m^2/A) at current density ``j`` (A/m^2)."""
    act = k.t1 + k.t2 / T + k.t3 / (T * T)
    return k.r1 + k.r2 * T + k.s * act / ((1.0 + act * j) * math.log(10.0))


@njit(cache=True, nogil=True)
def _current(k, P, T_C, guess):
    """:meth:`~.thermal.StackModel.current_A`: the stack current (A) drawing ``P`` (W) at
    ``T_C``, by Newton with the analytic slope of ``n U(I) I`` (increasing and convex in I:
    after a first step the iterates fall monotonically to the root), from ``guess``, to
    ``1e-12 P``."""
    if P <= 0.0:
        return 0.0
    n = k.n_cells
    i_max = P / n                       # U > 1 V per cell at any current
    i = guess if (guess > 0.0 and guess < i_max) else P / (n * 1.8)
    T = min(max(T_C, 10.0), 90.0)
    for _ in range(60):
        u = _u_cell(k, i, T_C)
        g = n * u * i - P
        if abs(g) <= 1e-12 * P:
            break
        jd = i / k.A_cell
        du = _ull_slope(k, jd, T) / k.A_cell
        if k.paper_model:
            du = k.R_int / n + du - _ull_slope(k, jd, k.T_ref) / k.A_cell
        step = g / (n * (u + i * du))
        i = i - step if 0.0 < i - step < i_max else 0.5 * (i + (0.0 if g > 0.0 else i_max))
    return i


@njit(cache=True, nogil=True)
def _h2(k, I, T_C):
    """:meth:`~.thermal.StackModel.h2_kg_s` (kg/s)."""
    T = min(max(T_C, 10.0), 90.0)
    dT = T - k.T_e
    f1 = max(k.f1 + 2.5 * dT, 1e-6)
    f2 = min(k.f2 - 2.5e-4 * dT, 1.0)
    j = 0.1 * I / k.A_cell
    return j * j / (f1 + j * j) * f2 * k.h2_per_A * I


@njit(cache=True, nogil=True)
def _heat(k, q, P_W, T_C):
    """:class:`~.thermal.HeatTable` ``q`` (W)."""
    if P_W <= 0.0:
        return 0.0
    nT, np_ = q.shape[0], q.shape[1]
    x = min(max((P_W - k.heat_p0) / k.heat_dp, 0.0), np_ - 1.000001)
    y = min(max((T_C - k.heat_T0) / k.heat_dT, 0.0), nT - 1.000001)
    i, j = int(x), int(y)
    fx, fy = x - i, y - j
    return ((1 - fy) * ((1 - fx) * q[j, i] + fx * q[j, i + 1])
            + fy * ((1 - fx) * q[j + 1, i] + fx * q[j + 1, i + 1]))


@njit(cache=True, nogil=True)
def _load_limit(k, T):
    """:meth:`~.thermal.ThermalParams.load_limit_frac`."""
    t_full = k.T_set - 10.0
    if T >= t_full:
        return 1.0
    x = (T - k.T_cold) / max(t_full - k.T_cold, 1e-9)
    return min(max(k.load_frac_cold + (1.0 - k.load_frac_cold) * x, k.load_frac_cold), 1.0)


# ------------------------------------------------------------------------------- the loop


@njit(cache=True, nogil=True)
def _reversal(x_next, st, rev, n_rev):
    """One point of :func:`rainflow.reversals`, streamed (``st``: x_last, x, d_last, count)."""
    if st[3] == 0.0:
        st[0] = x_next
        st[3] = 1.0
        return n_rev
    if st[3] == 1.0:
        st[1] = x_next
        st[2] = x_next - st[0]
        st[3] = 2.0
        rev[n_rev] = st[0]
        return n_rev + 1
    if x_next == st[1]:
        return n_rev
    d_next = x_next - st[1]
    if st[2] * d_next < 0.0:
        rev[n_rev] = st[1]
        n_rev += 1
    st[0], st[1] = st[1], x_next
    st[2] = d_next
    return n_rev


@njit(cache=True, nogil=True)
def _run(k, tb, v_all, parked, pot_all, term_all, pav, sav, t_amb_h, t0, n_warm, n, state,
         sums, rev, detail, rec, flags, cause_rec):
    n_tot = n_warm + n
    n_fc = k.n_fc
    lam_tab, pitch_tab, cpmax_tab, a_tab, wg, heat_q, h2_p, h2_q = tb
    priced = k.price_hot > 0.0 or k.price_cold > 0.0
    R = 1
    while R < n_fc + 2:        # a power of two: the ring index is a mask
        R *= 2
    rows = np.empty((R, _GRID + 1))
    next_row = 0
    w = state[0]
    beta_pl = state[1]
    p_prev = state[2]
    on_prev = state[3] > 0.5
    dwell = int(state[4])
    last_trip = state[5] > 0.5
    T = state[6]
    I_guess = state[8]
    st = np.zeros(4)       # the rainflow stream of this call's recorded seconds
    n_rev = 0
    for kk in range(n_tot):
        # rows of the forecast seconds kk .. kk + n_fc - 1 (the wind the rotor will see)
        while next_row < kk + n_fc:
            _row(k, wg, lam_tab, cpmax_tab, v_all[next_row] if not parked[next_row] else 0.0,
                 rows[next_row & (R - 1)])
            next_row += 1
        v = 0.0 if parked[kk] else v_all[kk]
        infeasible = False
        if parked[kk]:
            p_cmd, on, beta_ref = 0.0, False, 90.0
        else:
            avail = _avail_speed(k, a_tab, w)
            if avail > k.p_max:
                avail = k.p_max
            pp = _power_pitch(k, lam_tab, pitch_tab, w, v)
            p_ref, want_on = _greedy_onoff(k, avail, p_prev, on_prev)
            p_cmd, on, feas = _project(k, p_ref, want_on, w, v, pp, p_prev, on_prev, dwell,
                                       rows, kk, pav, R)
            infeasible = not feas
            if on and priced and not (on_prev and p_prev > 0.0):
                on = _start_pays(k, h2_p, h2_q, sav, kk, p_cmd, w, T)
                if not on:
                    p_cmd = 0.0
            if on and k.start_timing and not (on_prev and p_prev > 0.0):
                # Scheduler._start_deferred: a later start on the energy banked meanwhile
                de = 0.5 * k.M * (w * w - k.w_min * k.w_min)
                e0 = k.eta_min * (de if de > 0.0 else 0.0)
                if _best_delay(sav[kk:kk + k.n_fc], e0, k.e_rot_max, p_cmd, k.p_min, k.p_max,
                               k.r, h2_p, h2_q, 1.0, k.n_off, k.n_off, k.n_on) > 0:
                    on, p_cmd = False, 0.0
            beta_ref = pp if pp > 0.0 else 0.0
            if k.lead_pitch:
                kn = kk + 1
                v_next = (0.0 if parked[kn] else v_all[kn]) if kn < v_all.shape[0] else v
                d_s = _dfig_of(p_cmd, k.c0, k.c1, k.c2) if on else 0.0
                beta_ref = _lead_pitch(k, w, beta_pl, d_s, v, v_next, beta_ref)
        warm = False
        if on:
            cap = _load_limit(k, T) * k.p_rated
            if p_cmd > cap + 1e-12:
                p_cmd = cap if cap > k.p_min else k.p_min
                warm = True
        else:
            p_cmd = 0.0
        standby = False
        if (not on) and k.standby and T < k.T_set and not parked[kk] \
                and _avail_speed(k, a_tab, w) >= k.p_sb:
            standby = True
        if standby:
            d = k.d_sb
        elif on:
            d = _dfig_of(p_cmd, k.c0, k.c1, k.c2)
        else:
            d = 0.0
        w, beta_pl, curt, _ = _plant_step(k, w, beta_pl, d, v, beta_ref)
        q_sb = k.p_sb * k.P_base if standby else 0.0
        hi = int((t0 + kk) // 3600)
        T_amb = t_amb_h[hi if hi < t_amb_h.shape[0] else t_amb_h.shape[0] - 1]
        I_A = 0.0
        if on:
            PW = p_cmd * k.P_base
            q_gen = _heat(k, heat_q, PW, T)
            I_A = _current(k, PW, T, I_guess)
            I_guess = I_A
        else:
            q_gen = 0.0
        # thermal step (thermal.thermal_step)
        u_c = min(max((T - k.T_set + k.band) / k.band, 0.0), 1.0)
        q_cool = u_c * k.Q_cool_max * max(T - k.T_cw, 0.0) / max(k.T_set - k.T_cw, 1e-9)
        q_loss = (T - T_amb) / k.R_t
        T_new = T + (q_gen + q_sb - q_loss - q_cool) / k.C_t
        started = on and not on_prev
        stopped = on_prev and not on
        tripped = stopped and (p_prev > k.sd + 1e-9 or infeasible)
        if stopped:
            last_trip = tripped
        j = kk - n_warm
        if j >= 0:
            hr = j // 3600
            pot = pot_all[kk]
            cold_start = started and T < k.T_hot
            if on:
                u_cell = _u_cell(k, I_A, T)
                h2 = _h2(k, I_A, T)
            else:
                u_cell = 0.0
                h2 = 0.0
            if not on:
                if parked[kk]:
                    c = -1
                elif last_trip:
                    c = _C_TRIPS
                elif pot < k.p_min:
                    c = _C_MIN_LOAD
                else:
                    c = _C_STOPPED
                short = pot
                full = 0.0
            else:
                full = max(pot - k.p_max, 0.0)
                short = max(min(pot, k.p_max) - p_cmd, 0.0)
                if warm:
                    c = _C_WARMUP
                elif p_cmd >= p_prev + k.r - 1e-9 and on_prev:
                    c = _C_RAMP
                else:
                    c = _C_RESERVE
            sb_draw = _dfig_of(k.p_sb, k.c0, k.c1, k.c2) if standby else 0.0
            s = sums[hr]
            s[0] += v_all[kk]
            s[1] += term_all[kk]
            s[2] += pot
            s[3] += p_cmd
            if on:
                s[4] += d
                s[12] += 1.0
                s[17] += p_cmd
                s[18] += u_cell * p_cmd
            s[5] += curt
            s[6] += sb_draw
            s[7] += h2
            if started:
                s[8] += 1.0
            if stopped:
                s[9] += 1.0
            if tripped:
                s[10] += 1.0
            if cold_start:
                s[11] += 1.0
            if standby:
                s[13] += 1.0
            if (not on) and (not standby) and T < k.T_hot:
                s[14] += 1.0
            s[15] += T
            if T > s[16]:
                s[16] = T
            if c >= 0:
                s[19 + c] += short
            s[19 + _C_FULL] += full
            n_rev = _reversal(p_cmd / k.p_rated, st, rev, n_rev)
            if detail:
                rc = rec[j]
                rc[0], rc[1], rc[2], rc[3], rc[4] = v_all[kk], p_cmd, pot, term_all[kk], T
                rc[5], rc[6], rc[7] = u_cell, I_A, h2
                rc[8] = d if (on or standby) else 0.0
                rc[9], rc[10], rc[11] = curt, sb_draw, q_cool
                rc[12], rc[13], rc[14], rc[15] = w, beta_pl, v, beta_ref
                fl = flags[j]
                fl[0], fl[1], fl[2], fl[3], fl[4], fl[5] = on, standby, started, stopped, \
                    tripped, cold_start
                cause_rec[j] = c
        T = T_new
        dwell = dwell + 1 if on == on_prev else 1
        p_prev = p_cmd if on else 0.0
        on_prev = on
    state[0], state[1], state[2], state[3] = w, beta_pl, p_prev, 1.0 if on_prev else 0.0
    state[4], state[5], state[6] = dwell, 1.0 if last_trip else 0.0, T
    state[8] = I_guess
    # the last point of the load is a reversal (rainflow.reversals); one point alone is none
    if st[3] == 1.0:
        n_rev = 0
    elif st[3] == 2.0:
        rev[n_rev] = st[1]
        n_rev += 1
    return n_rev


@njit(cache=True, nogil=True)
def rainflow_sum(rev):
    """Sum of ``range * count`` of the rainflow cycles of the reversal points ``rev`` (half
    cycles count one half): the four-point algorithm of :func:`rainflow.extract_cycles`
    (ASTM E1049-85 5.4.4), compiled; :func:`swse_opt.annual.degradation.rainflow_damage` of
    the same series up to the order of the summation (tested against the package)."""
    n = rev.shape[0]
    stack = np.empty(n)
    m = 0
    total = 0.0
    for i in range(n):
        stack[m] = rev[i]
        m += 1
        while m >= 3:
            X = abs(stack[m - 1] - stack[m - 2])
            Y = abs(stack[m - 2] - stack[m - 3])
            if X < Y:
                break
            if m == 3:
                total += 0.5 * Y          # Y holds the starting point: a half cycle
                stack[0], stack[1] = stack[1], stack[2]
                m = 2
            else:
                total += Y                # a full cycle: drop its peak and valley
                stack[m - 3] = stack[m - 1]
                m -= 2
    for i in range(m - 1):
        total += 0.5 * abs(stack[i] - stack[i + 1])
    return total


@njit(cache=True, nogil=True)
def hysteresis_mask(v_mean, v_on, v_off, state0):
    """Parked seconds: on from the first ``v_mean >= v_on`` until ``v_mean < v_off``,
    ``state0`` before the first value (:func:`swse_opt.annual.engine.parked_mask`)."""
    out = np.zeros(v_mean.shape[0], dtype=np.bool_)
    state = state0
    for i in range(v_mean.shape[0]):
        if state and v_mean[i] < v_off:
            state = False
        elif (not state) and v_mean[i] >= v_on:
            state = True
        out[i] = state
    return out


def simulate_seconds(k: KernelConsts, tb: KernelTables, v_all, parked, pot_all, term_all, pav,
                     sav, t_amb_h, t0: int, n_warm: int, n: int, state: np.ndarray,
                     detail: bool = False) -> dict:
    """Run the kernel over ``n_warm + n`` seconds (the first ``n_warm`` not recorded).

    Parameters
    ----------
    k : KernelConsts
    tb : KernelTables
    v_all : numpy.ndarray
        1-s hub wind (m/s) from second ``t0``, at least ``n_warm + n + k.n_ahead`` values.
    parked : numpy.ndarray of bool
        Turbine parked (no wind reaches the rotor), same length.
    pot_all, term_all : numpy.ndarray
        Steady available electrolyzer power and DFIG terminal power (pu) per second (0 while
        parked), the engine's ``e_avail`` and ``e_wind``.
    pav : numpy.ndarray
        Available power of the lull rule (pu) per second of the rotor wind.
    sav : numpy.ndarray
        What the wind can give the start price's stint (pu) per second (:func:`stint_avail`;
        read only with a start price).
    t_amb_h : numpy.ndarray
        Hourly ambient temperature of the record (degC).
    t0 : int
        Second of the record of ``v_all[0]``.
    n_warm, n : int
        Warm-up and recorded seconds (``n`` a multiple of 3600).
    state : numpy.ndarray
        :data:`STATE_FIELDS` at ``t0``, updated in place to the state after the last second.
    detail : bool
        Also return the 1-s trace.

    Returns
    -------
    dict
        ``sums`` (hours x :data:`N_SUMS`), ``reversals`` (the load's rainflow reversal points,
        pu of rating, of the recorded seconds); with ``detail`` ``rec`` (n x
        :data:`DETAIL_FLOAT`), ``flags`` (n x :data:`DETAIL_FLAGS`) and ``cause`` (int8).
    """
    hours = n // 3600
    sums = np.zeros((hours, N_SUMS))
    sums[:, 16] = -np.inf
    rev = np.empty(n + 1)
    m = n if detail else 1
    rec = np.zeros((m, len(DETAIL_FLOAT)))
    flags = np.zeros((m, len(DETAIL_FLAGS)), dtype=np.bool_)
    cause = np.full(m, -1, dtype=np.int8)
    n_rev = _run(k, tb, np.ascontiguousarray(v_all, dtype=float), np.ascontiguousarray(parked),
                 np.ascontiguousarray(pot_all, dtype=float),
                 np.ascontiguousarray(term_all, dtype=float), np.ascontiguousarray(pav, float),
                 np.ascontiguousarray(sav, float),
                 np.ascontiguousarray(t_amb_h, dtype=float), int(t0), int(n_warm), int(n),
                 state, sums, rev, bool(detail), rec, flags, cause)
    out = {"sums": sums, "reversals": rev[:n_rev]}
    if detail:
        out.update(rec=rec, flags=flags, cause=cause)
    return out
