"""Convex scheduler in lulls: the stop timed with the on/off model (:mod:`.stop_planning`).

The fixed-pattern problem (:meth:`Transcription.fix_pattern`) is checked against the pattern's
own rules and an independent energy balance; the planner against winds whose best stop is
obvious; the scheduler against the offline optimum's stop on the README's 9 m/s lull.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swse_opt.components.rotor import kinetic_energy_pu_s
from swse_opt.errors import SchedulerError
from swse_opt.scheduling import (
    ConvexScheduler,
    PlantState,
    SchedulingProblem,
    Transcription,
)
from swse_opt.scheduling.backends.ipm import IpmBackend
from swse_opt.scheduling.onoff import onoff_limits
from swse_opt.scheduling.stop_planning import StopPlanner
from swse_opt.studies.hydrogen import CONVEX_KE_WEIGHT_TUNED, readme_wind


@pytest.fixture(scope="module")
def problem(params):
    return SchedulingProblem.from_params(params, 1.0, h2_model="quadratic", aero_lines=7,
                                         slack_penalty=50.0, ke_weight=CONVEX_KE_WEIGHT_TUNED)


@pytest.fixture(scope="module")
def fixed(problem):
    tr = Transcription(problem, 40)
    return tr, IpmBackend(tr, warm_start=False)


@settings(max_examples=15, deadline=None)
@given(j=st.integers(1, 20), n_off=st.integers(3, 15), v=st.floats(6.0, 12.0),
       p0=st.floats(0.1, 0.6))
def test_a_fixed_pattern_keeps_its_rules_and_the_rotor_energy_balance(problem, fixed, j, n_off,
                                                                      v, p0):
    """Off steps make nothing, on steps at least P_min, the stop from at most SD, the restart at
    most SU, ramps elsewhere; while off the kinetic energy gains at most dt times the largest
    aerodynamic power (no DFIG draw), checked with the availability table directly."""
    tr, be = fixed
    lim = problem.limits
    j = max(j, int(np.ceil((p0 - lim.shutdown_pu) / lim.ramp_step_pu - 1e-9)))
    on = np.ones(tr.n, dtype=bool)
    on[j:j + n_off] = False
    winds = np.full(tr.n, v)
    tr.update(p0, True, 1.0, winds)
    tr.fix_pattern(on)
    x, status, _ = be.solve()
    assert status == "optimal"
    p, K = x[tr.blocks["p"]], x[tr.blocks["K"]]
    assert np.all(np.abs(p[~on]) <= 1e-7)
    assert np.all(p[on] >= lim.p_min_pu - 1e-7)
    assert p[j - 1] <= lim.shutdown_pu + 1e-7
    if j + n_off < tr.n:
        assert p[j + n_off] <= lim.startup_pu + 1e-7
    steps = np.r_[p0, p]
    moves = np.abs(np.diff(steps))
    legal = np.ones(tr.n, dtype=bool)
    legal[[j, min(j + n_off, tr.n - 1)]] = False
    assert np.all(moves[legal] <= lim.ramp_step_pu + 1e-7)
    K_prev = np.r_[kinetic_energy_pu_s(problem.params, 1.0), K[:-1]]
    gain = K - K_prev
    a_max = problem.table.a_max(winds)
    assert np.all(gain[~on] <= lim.dt_s * a_max[~on] + 1e-6)


def test_update_restores_the_relaxed_problem_after_a_fixed_pattern(problem):
    """A pattern is bounds only: the next update solves the same problem as a fresh one."""
    winds = np.linspace(9.0, 6.0, 40)
    tr, fresh = Transcription(problem, 40), Transcription(problem, 40)
    be, be_f = IpmBackend(tr, warm_start=False), IpmBackend(fresh, warm_start=False)
    on = np.ones(40, dtype=bool)
    on[5:20] = False
    tr.update(0.2, True, 0.9, winds)
    tr.fix_pattern(on)
    be.solve()
    tr.update(0.2, True, 0.9, winds)
    fresh.update(0.2, True, 0.9, winds)
    x1, _, f1 = be.solve()
    x2, _, f2 = be_f.solve()
    assert f1 == pytest.approx(f2, rel=1e-7, abs=1e-9)
    assert np.allclose(x1, x2, atol=1e-5)


def _planner(problem, params):
    n_on, n_off = onoff_limits(params).steps(1.0)
    return StopPlanner(problem, n_on, n_off, 30, 12)


def test_the_planner_stops_now_when_no_wind_is_left_and_never_in_a_steady_wind(problem, params):
    """At SD with the minimum on time served: a calm leaves only the stop (staying on would
    need a rotor that is not there); a steady 10 m/s, no stop; a 3-s dip the rotor bridges, no
    stop either."""
    pl = _planner(problem, params)
    state = PlantState(0.0, 0.75, 0.1, True, 2.0, 1000)
    calm = pl.choose(state, np.full(pl.window, 2.0))
    assert calm is not None and calm.stop_step == 0
    steady = pl.choose(PlantState(0.0, 1.0, 0.1, True, 10.0, 1000), np.full(pl.window, 10.0))
    assert steady is not None and steady.stop_step is None
    dip = np.full(pl.window, 10.0)
    dip[2:5] = 4.0
    bridged = pl.choose(PlantState(0.0, 1.0, 0.3, True, 10.0, 1000), dip)
    assert bridged is not None and bridged.stop_step is None


def test_the_planner_never_plans_a_stop_it_cannot_reach(problem, params):
    """From 0.4 pu the ramp needs 6 steps to SD; after 10 s on, the minimum on time 50 more."""
    pl = _planner(problem, params)
    ch = pl.choose(PlantState(0.0, 0.8, 0.4, True, 2.0, 1000), np.full(pl.window, 2.0))
    assert ch is not None and ch.stop_step == 6
    assert pl.choose(PlantState(0.0, 0.8, 0.1, True, 2.0, 10), np.full(pl.window, 2.0)) is None


def _runs(params, v):
    return {sp: ConvexScheduler(params, horizon_s=30.0, ke_weight=CONVEX_KE_WEIGHT_TUNED,
                                stop_planning=sp, lull_stops=sp).run(v, bound=False)
            for sp in (True, False)}


def test_the_timed_stop_restarts_when_the_wind_returns_on_the_9_mps_lull(params):
    """The lull of the README's 9 m/s wind (seed 2, t = 300-470 s): a dip to 4.8 m/s at 363 s,
    a gust the relaxed plan rides at low power, then 50 s at 3.5-7 m/s; the wind is back from
    429 s. The offline optimum stops at 365 s and restarts at 425 s. Timed with the on/off
    model the stop comes within 5 s of that, and the schedule makes more hydrogen than the
    relaxed plan's late stop (377 s, restart 437 s, after the wind is back); no trip."""
    v = readme_wind(2, 9.0)[300:470]
    runs = _runs(params, v)
    stops = {sp: 300 + int(np.flatnonzero(np.diff(r.columns["ael_on"].astype(int)) < 0)[0]) + 1
             for sp, r in runs.items()}
    planned, late = runs[True].totals, runs[False].totals
    assert planned.trips == 0 and planned.ramp_violations == 0
    assert planned.balance_violations == 0 and planned.stops == 1
    assert abs(stops[True] - 365) <= 5 and stops[False] >= 375, stops
    assert planned.h2_kg > late.h2_kg * 1.01, (planned.h2_kg, late.h2_kg)


def test_a_sudden_deep_lull_is_met_by_the_same_stop_either_way(params):
    """A 60-s calm at 4 m/s from t = 80 s inside 9.5 m/s: no timing question (the rotor cannot
    carry P_min into it); planned or not, one stop within 4 s of the calm's start, the restart
    60 s later, and the planned run never more than 0.1 % below the other, nor more than 0.5 %
    above (measured: 0.5545 planned, 0.5539 kg not; the planned stop comes a step earlier)."""
    t = np.arange(200.0)
    v = np.where((t >= 80) & (t < 140), 4.0, 9.5)
    runs = _runs(params, v)
    for sp, r in runs.items():
        ch = np.flatnonzero(np.diff(r.columns["ael_on"].astype(int)))
        assert r.totals.trips == 0 and r.totals.stops == 1, sp
        assert 79 <= ch[0] <= 84 and ch[1] - ch[0] == 60, (sp, ch)
    ratio = runs[True].totals.h2_kg / runs[False].totals.h2_kg
    assert 1.0 - 1e-3 <= ratio <= 1.0 + 5e-3, ratio


def test_a_stop_window_shorter_than_the_restart_time_is_refused(params):
    with pytest.raises(SchedulerError, match="stop_window_s = 30"):
        ConvexScheduler(params, stop_window_s=30.0)
