"""The lull-local bridge/stop decision (:mod:`swse_opt.scheduling.lulls`, issue 21)."""

import numpy as np
import pytest

from swse_opt.params import load_params
from swse_opt.scheduling import ConvexScheduler
from swse_opt.scheduling.lulls import (
    best_start_delay,
    bridge_hold_steps,
    lull_fragments,
    lull_reach_steps,
    lull_window_steps,
    planned_lull_stop,
    wind_back_step,
)
from swse_opt.studies.hydrogen import CONVEX_KE_WEIGHT_TUNED, readme_wind


def test_the_lull_ends_when_the_wind_has_repaid_it():
    # P_min 0.1: deficits 0.05 + 0.05 at steps 2-3, surpluses 0.02, 0.03, 0.05 after
    a = np.array([0.3, 0.3, 0.05, 0.05, 0.12, 0.13, 0.15, 0.0, 0.3])
    assert lull_window_steps(a, 0.1, 10) == 7          # cumulative -0.1+0.02+0.03+0.05 = 0
    assert lull_window_steps(a, 0.1, 2) == 0           # starts at 2: not within 2 steps
    assert lull_window_steps(np.full(5, 0.05), 0.1, 5) == 5    # not repaid: the whole forecast
    assert lull_fragments(a, 0.1, 9) == [(2, 7), (7, 9)]    # the second not repaid by the end


def test_a_short_gap_does_not_split_a_lull():
    # a 1-step gap repays 0.01 of a 0.1 deficit: one lull, to the step after the repayment
    a = np.array([0.0, 0.11, 0.0, 0.3, 0.3])
    assert lull_window_steps(a, 0.1, 5) == 4


def test_the_hold_covers_the_descent_the_minimum_on_time_and_the_lull():
    assert bridge_hold_steps(0.4, 0.05, 0.1, 0, 0) == 7          # (0.4 - 0.1) / 0.05 + 1
    assert bridge_hold_steps(0.1, 0.05, 0.1, 30, 12) == 30
    assert bridge_hold_steps(0.1, 0.05, 0.1, 0, 12) == 12
    assert lull_reach_steps(20, 60, 18) == 158


def test_the_stop_is_timed_so_the_restart_time_ends_when_the_wind_is_back():
    # the lull 10..39 cannot be crossed; the wind is back (and stays) from 40; off time 20
    a = np.r_[np.full(10, 0.3), np.zeros(30), np.full(80, 0.6)]
    assert wind_back_step(a, 0.1, 10, 15) == 40
    j = planned_lull_stop(a, 0.1, 0.9, 100, 20, 15, 17, lambda end: False)
    assert j == 20            # t_back - n_off (0.3 < p_top 0.6: no later stop pays); the
    #                           projection stops earlier if the rotor cannot carry P_min
    # the same wind before and after: a later stop pays as much as the restart costs -> at
    # the lull's start
    b = np.r_[np.full(30, 0.6), np.zeros(10), np.full(80, 0.6)]
    assert planned_lull_stop(b, 0.1, 0.9, 100, 20, 15, 17, lambda end: False) == 30
    assert planned_lull_stop(b, 0.1, 0.9, 100, 20, 15, 17, lambda end: True) is None


@pytest.mark.slow
def test_the_double_lull_of_issue_21_is_bridged_then_stopped_for():
    """Seed 20261215, 8.5 m/s (README settings): an independent whole-series optimum (direct
    collocation, issue 21) makes 1.8230 kg; it bridges the lull at 200-208 s and stops once,
    for the lull at 303-321 s. The convex scheduler made 92.4 % of it with the 120-s bridge
    window (stopped inside the first lull, restarts refused for 100 s); with the lull-local
    decision it bridges the first and stops once, measured 1.8123 kg (99.41 %)."""
    p = load_params("paper-1p5mw")
    v = readme_wind(20261215, 8.5)
    r = ConvexScheduler(p, horizon_s=30.0, ke_weight=CONVEX_KE_WEIGHT_TUNED).run(v, bound=False)
    t = r.totals
    on = np.asarray(r.columns["ael_on"], dtype=bool)
    assert t.trips == 0 and t.ramp_violations == 0 and t.balance_violations == 0
    assert on[195:215].all()                       # the first lull bridged
    assert t.stops == 1 and not on[305:325].any()   # one stop, for the second
    assert t.h2_kg >= 0.99 * 1.8230


def test_a_start_waits_for_the_rotor_energy_that_carries_it_through_the_lull():
    """Dyadic numbers, a linear hydrogen rate h = 1e-3 p kg/s and a ramp that does not bind,
    so the plans can be summed by hand. P_min 0.125; the wind gives 0.0625 for 60 s, then 0.5;
    the rotor holds 1.25 pu s, the restart time is 30 s. Start now: 20 s at P_min, the rotor
    is empty, off 30 s (banking 1.875), 10 s at P_min to the wind's return, 60 s at 0.5:
    30 h(P_min) + 60 h(0.5). Start after j s: the rotor holds 1.25 + 0.0625 j, which carries
    P_min for 20 + j s; from j = 20 that reaches the wind's return: (60 - j) h(P_min) +
    60 h(0.5), the most at j = 20 (every other delay runs dry, restarts later or loses steps
    at P_min)."""
    a = np.r_[np.full(60, 0.0625), np.full(60, 0.5)]
    args = (1.25, 8.0, 0.125, 0.125, 1.0, 1.0, [0.0, 1.0], [0.0, 1e-3], 1.0, 30)
    assert best_start_delay(a, *args, 30) == 20
    assert best_start_delay(a, *args, 10) == 0          # no delay within reach carries through
    # where the wind carries P_min the earliest start makes the most
    assert best_start_delay(np.full(120, 0.2), *args, 30) == 0
