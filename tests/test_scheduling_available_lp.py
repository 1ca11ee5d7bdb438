"""The lean storage-free rolling LP (AvailableLPScheduler) against independent solutions."""

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swse_opt.scheduling import AvailableLPScheduler, PlantState, project_setpoint
from swse_opt.scheduling.available_lp import AvailableLP, cvxpy_peer
from swse_opt.scheduling.bound import envelope_schedule
from swse_opt.wind import stochastic_wind


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.0, 0.8), min_size=5, max_size=60), st.floats(0.0, 0.8))
def test_plan_is_the_two_pass_envelope(caps, p_prev):
    """The LP optimum equals the O(T) envelope (the component-wise maximal trajectory)."""
    r = 0.03
    caps = np.array(caps)
    lp = AvailableLP(caps.size, r, 1.0)
    x, status, _ = lp.solve(caps, p_prev)
    assert status == "optimal"
    env = envelope_schedule(caps, r, first_hi=p_prev + r)
    np.testing.assert_allclose(x, env, atol=1e-7)


def test_highs_and_cvxpy_agree(params60):
    s = AvailableLPScheduler(params60, horizon_s=120.0)
    v = stochastic_wind(300, dt_s=1.0, mean_mps=10.0, seed=4).v_mps
    prob, _, cap, hi0 = cvxpy_peer(s.n_horizon, s.limits.ramp_step_pu, s.lp.c)
    for k in (0, 50, 130):
        caps = s.caps(v[k:k + s.n_horizon])
        x, _, f = s.lp.solve(caps, 0.2)
        cap.value, hi0.value = caps, min(caps[0], 0.2 + s.limits.ramp_step_pu)
        prob.solve(solver=cp.CLARABEL)
        assert f == pytest.approx(prob.value, rel=1e-6)


def test_run_respects_limits_and_never_falls_back(params60):
    w = stochastic_wind(180, dt_s=0.05, mean_mps=10.0, seed=7)
    res = AvailableLPScheduler(params60).run(w, forecast="perfect")
    t = res.totals
    assert t.fallbacks == 0 and t.ramp_violations == 0 and t.range_violations == 0
    assert 0 < t.h2_kg and t.bound_pct <= 100.0 + 1e-6


def test_default_horizon_is_the_feasibility_length(params60):
    s = AvailableLPScheduler(params60)
    lim = s.limits
    assert s.n_horizon == int(np.ceil(lim.p_max_pu / lim.ramp_step_pu - 1e-9))


def test_first_move_is_projected(params60):
    s = AvailableLPScheduler(params60, horizon_s=30.0)
    state = PlantState(t_s=0.0, omega_pu=1.0, p_ael_pu=0.5, ael_on=True, v_wind_mps=10.0)
    sp = s.step(state, np.full(30, 3.0))          # the wind collapses: a drop is needed
    pr = project_setpoint(params60, state, sp.p_ael_ref_pu, 1.0, want_on=sp.ael_on,
                          limits=s.limits)
    assert pr.p_ael_pu == pytest.approx(sp.p_ael_ref_pu) and not pr.changed
