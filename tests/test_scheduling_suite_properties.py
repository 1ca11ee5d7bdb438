"""Invariants of every scheduler on windows of the benchmark's wind suite (issue 21, deliver 5).

Fixed examples (hypothesis, derandomized; each example builds fresh schedulers, so the tests
pass alone and in any order): 150-s windows cut from the suite winds at a drawn offset,
perfect forecast, the README table's settings.
"""

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swse_opt.params import load_params
from swse_opt.scheduling.offline import pattern_intervals
from swse_opt.scheduling.onoff import onoff_limits
from swse_opt.studies.hydrogen import default_schedulers
from swse_opt.studies.wind_suite import suite_winds

GREEDY_TOLERANCE = 0.005
"""NMPC and convex may fall below greedy by at most 0.5 % of greedy's hydrogen on a window:
on a 150-s window the end effect (greedy spends the rotor's energy at the end, the optimizing
schedulers keep a terminal reserve; up to about 1.8 s of rated power, 1-2 % of a window at
low wind) is not a scheduling loss; 0.5 % is what is allowed of it."""


@functools.lru_cache(maxsize=1)
def _suite():
    return tuple((w["name"], w["v"]) for w in suite_winds(include_measured=False))


@pytest.fixture(scope="module")
def params():
    return load_params("paper-1p5mw")


def _window(i, offset):
    name, v = _suite()[i % len(_suite())]
    a = int(offset) % (v.size - 150)
    return name, v[a:a + 150]


def _dwell_ok(on, n_on, n_off):
    on = np.asarray(on, dtype=bool)
    T = on.size
    return (all(b - a >= n_on for a, b in pattern_intervals(on) if a > 0 and b < T)
            and all(b - a >= n_off for a, b in pattern_intervals(~on) if a > 0 and b < T))


@pytest.mark.slow
@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(i=st.integers(0, 25), offset=st.integers(0, 449))
def test_no_scheduler_violates_a_limit_on_suite_windows(params, i, offset):
    """Pitch rate: with the measured pitch in the state, every scheduler starts the pitch early
    enough to hold omega_C at its 10 deg/s limit (``lead_pitch``); before it the suite's 1-s
    gusts (e.g. 13.5 -> 16.7 m/s on ``turb-12.8-ti0.20``) took the speed 0.014 pu above
    omega_C on 11-50 steps per scheduler, and no step of a suite window may now."""
    name, v = _window(i, offset)
    n_on, n_off = onoff_limits(params).steps(1.0)
    makers = default_schedulers(params)
    for m in ("greedy", "convex", "NMPC-20"):
        res = makers[m]().run(v, bound=False)
        t = res.totals
        assert t.trips == 0 and t.ramp_violations == 0 and t.range_violations == 0, (name, m)
        assert t.balance_violations == 0, (name, m)
        assert t.pitch_rate_violations == 0, (name, m)
        danger = any("in danger" in str(x) or "forced stop" in str(x)
                     for x in res.columns["message"])
        if not danger:
            assert _dwell_ok(res.columns["ael_on"], n_on, n_off), (name, m)


@pytest.mark.slow
@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(i=st.integers(0, 25), offset=st.integers(0, 449))
def test_nmpc_and_convex_are_not_below_greedy_on_suite_windows(params, i, offset):
    name, v = _window(i, offset)
    makers = default_schedulers(params)
    h = {m: makers[m]().run(v, bound=False).totals.h2_kg for m in ("greedy", "convex", "NMPC-20")}
    for m in ("convex", "NMPC-20"):
        assert h[m] >= h["greedy"] * (1 - GREEDY_TOLERANCE), (name, h)
