"""Economic NMPC scheduler: model consistency, solver agreement, closed loop, fallback."""

import dataclasses

import numpy as np
import pytest

from swse_opt.components.chain_losses import dfig_power_for_ael_pu
from swse_opt.errors import SchedulerError
from swse_opt.scheduling import PlantState, perfect_forecast
from swse_opt.scheduling.greedy import GreedyScheduler
from swse_opt.scheduling.hydrogen_map import h2_rate_kg_s_of_pu
from swse_opt.scheduling.nmpc import NMPCScheduler, hydrogen_rate_function, nmpc_model
from swse_opt.scheduling.plant import (
    OMEGA_C_TOL_PU,
    SchedulingPlant,
    kinetic_energy_pu_s,
    rotor_constants,
    rotor_dynamics,
    rotor_step,
)
from swse_opt.wind import stochastic_wind

DT = 0.2


@pytest.fixture(scope="module")
def wind():
    """70 s of turbulent wind around 11 m/s (perfect forecast = this series)."""
    return np.asarray(stochastic_wind(70.0, DT, mean_mps=11.0, seed=3).v_mps)


@pytest.fixture(scope="module")
def runs(params, wind):
    """NMPC (10 s horizon) and greedy on the same plant and wind, 60 s, started on."""
    nmpc = NMPCScheduler(params, DT)
    kw = dict(forecast="perfect", t_end=60.0, bound=False, ael_on0=True)
    return nmpc, nmpc.run(wind, **kw), GreedyScheduler(params, DT).run(wind, **kw)


def test_hydrogen_map_matches_the_electrolyzer_model(params):
    h2 = hydrogen_rate_function(params)
    p = np.array([0.1, 0.3, 0.6, 0.855])
    want = h2_rate_kg_s_of_pu(params, p)
    np.testing.assert_allclose(np.asarray(h2(p.reshape(1, -1))).ravel(), want, rtol=1e-9)


def test_model_is_the_plant_rotor(params):
    """K-state RK4 step = plant rotor over 0.2 s, and dK/dt = M omega rotor_dynamics(...)."""
    sched = NMPCScheduler(params, DT, horizon_s=1.0)
    m, c = sched.model, rotor_constants(params)
    tiny = nmpc_model(sched.params, dataclasses.replace(sched.limits, dt_s=1e-5))
    rotor = rotor_dynamics(params)
    for w0, v, p_prev, r in ((0.9, 9.0, 0.4, 0.5), (1.15, 12.0, 0.8, -1.0), (0.75, 7.0, 0.2, 0.0)):
        x = [float(kinetic_energy_pu_s(params, w0)), p_prev]
        K1, p1 = np.asarray(m.step(x, [r, 0.0], v)).ravel()
        assert p1 == pytest.approx(p_prev + r * m.ramp_pu_s * DT, abs=1e-15)
        d = float(dfig_power_for_ael_pu(p1, sched.params.losses))
        w_ref = rotor_step(params, w0, v, 0.0, d, DT, n_sub=16)
        assert np.sqrt(2.0 * K1 / c.M_s) == pytest.approx(w_ref, abs=2e-6)
        Kh = float(np.asarray(tiny.step([x[0], p1], [0.0, 0.0], v))[0, 0])
        dK_dt = c.M_s * w0 * float(rotor(w0, v, 0.0, d))
        assert (Kh - x[0]) / 1e-5 == pytest.approx(dK_dt, rel=1e-4, abs=1e-6)


def _closed_loop(scheds, params, wind, n, omega0=1.0, p0=0.5):
    """Drive the plant with ``scheds[0]``; every scheduler solves the same (state, forecast)."""
    plant = SchedulingPlant(params, DT, omega0)
    st = PlantState(0.0, omega0, p0, True, wind[0])
    out = []
    for k in range(n):
        fc = perfect_forecast(wind, k, scheds[0].n_horizon)
        sols = [s.solve_horizon(st, fc) for s in scheds]
        out.append(sols)
        p = float(sols[0].p_ael_pu[0])
        smp = plant.step(p, True, wind[k], 0.0)
        st = PlantState((k + 1) * DT, smp.omega_pu, p, True, wind[k + 1])
    return out


@pytest.mark.parametrize("soft", [True, False])
def test_ipopt_and_sqpmethod_agree(params, wind, soft):
    """Same NLP, both solvers, cold first step then shifted warm starts: objectives to 1e-6."""
    scheds = [NMPCScheduler(params, DT, horizon_s=6.0, solver=s, soft=soft)
              for s in ("sqpmethod", "ipopt")]
    for a, b in _closed_loop(scheds, params, wind, 15):
        assert a.status == b.status == "optimal", (a.message, b.message)
        assert a.objective == pytest.approx(b.objective, rel=1e-6)
        assert a.h2_kg == pytest.approx(b.h2_kg, rel=1e-5)
        np.testing.assert_allclose(a.p_ael_pu, b.p_ael_pu, atol=2e-4)


def test_plans_respect_ramp_range_and_speed_limits(params, wind):
    sched = NMPCScheduler(params, DT, horizon_s=6.0)
    lim, c = sched.limits, rotor_constants(params)
    p_prev = 0.5
    for (sol,) in _closed_loop([sched], params, wind, 25, p0=p_prev):
        assert sol.status in ("optimal", "soft")
        p = np.r_[p_prev, sol.p_ael_pu]
        assert np.all(np.abs(np.diff(p)) <= lim.ramp_step_pu * (1 + 1e-9) + 1e-12)
        assert np.all((p[1:] >= lim.p_min_pu - 1e-9) & (p[1:] <= lim.p_max_pu + 1e-9))
        assert np.all(sol.omega_pu[1:] <= c.omega_max + 1e-9)
        if sol.status == "optimal":
            assert np.all(sol.omega_pu[1:] >= c.omega_min - 1e-9)
        assert np.all(sol.curtail >= -1e-9)
        p_prev = float(sol.p_ael_pu[0])


def test_nmpc_beats_greedy_with_a_perfect_forecast(runs):
    _, r_nmpc, r_greedy = runs
    assert r_nmpc.totals.h2_kg >= r_greedy.totals.h2_kg
    assert r_nmpc.totals.fallbacks == 0


def test_nmpc_beats_greedy_from_off(params):
    """Second wind (10 m/s, other seed), both started off: the start-up rule included."""
    wind = np.asarray(stochastic_wind(70.0, DT, mean_mps=10.0, seed=0).v_mps)
    kw = dict(forecast="perfect", t_end=60.0, bound=False, ael_on0=False)
    r_nmpc = NMPCScheduler(params, DT).run(wind, **kw)
    r_greedy = GreedyScheduler(params, DT).run(wind, **kw)
    assert r_nmpc.totals.starts >= 1
    assert r_nmpc.totals.h2_kg >= r_greedy.totals.h2_kg


def test_wind_collapse_ramps_down_without_fallback(params):
    """12 -> 6 m/s in 2 s at full load: physically infeasible; the soft NLP keeps solving and
    ramps down at the limit until the rotor is spent (then the projection trips it)."""
    t = np.arange(0.0, 20.0, DT)
    wind = np.interp(t, [0.0, 1.0, 3.0, 20.0], [12.0, 12.0, 6.0, 6.0])
    sched = NMPCScheduler(params, DT, horizon_s=6.0)
    r = sched.run(wind, t_end=8.0, bound=False, ael_on0=True)
    assert r.totals.fallbacks == 0
    c = r.columns
    on = c["ael_on"].astype(bool)
    assert {"soft"} <= set(c["status"].astype(str))
    dp = np.diff(c["p_ael_pu"][on])
    np.testing.assert_allclose(dp, -sched.limits.ramp_step_pu, atol=1e-9)


def test_nmpc_setpoints_within_limits(runs):
    sched, r, _ = runs
    t, lim = r.totals, sched.limits
    assert t.ramp_violations == 0 and t.range_violations == 0
    c = r.columns
    on = c["ael_on"].astype(bool)
    p, pp = c["p_ael_pu"], np.r_[c["p_ael_pu"][0], c["p_ael_pu"][:-1]]
    both = on & np.r_[True, on[:-1]]
    assert np.all(np.abs(p - pp)[both] <= lim.ramp_step_pu + 1e-9)
    assert np.all((p[on] >= lim.p_min_pu - 1e-9) & (p[on] <= lim.p_max_pu + 1e-9))
    # the projection never had to move an NMPC setpoint
    assert not any("clipped" in str(m) for m in c["message"])


def test_rotor_speed_within_limits_in_the_plant(runs, params):
    _, r, _ = runs
    w = np.r_[r.columns["omega_pu"], r.columns["omega_end_pu"]]
    assert np.all(w >= params.turbine.omega_B - 1e-6)
    # above omega_C only where the pitch-rate limit kept the pitch from holding it, and then
    # well below the overspeed trip
    ok = r.columns["pitch_rate_ok"].astype(bool)
    assert np.all(r.columns["omega_end_pu"][ok] <= params.turbine.omega_C + OMEGA_C_TOL_PU)
    assert np.all(w < params.protection.omega_trip)
    assert r.totals.balance_violations == 0


@pytest.mark.parametrize("exc", [RuntimeError, ValueError])
def test_forced_solver_failure_falls_back(params, wind, monkeypatch, exc):
    sched = NMPCScheduler(params, DT, horizon_s=4.0)
    st = PlantState(0.0, 1.0, 0.5, True, wind[0])
    fc = perfect_forecast(wind, 0, sched.n_horizon)
    assert sched.step(st, fc).status == "optimal"

    def boom(*args, **kwargs):
        raise exc("forced solver failure")

    monkeypatch.setattr(sched, "_call_solver", boom)
    sp = sched.step(st, fc)
    assert sp.status == "fallback"
    assert "forced solver failure" in sp.message and "nmpc" in sp.message
    lim = sched.limits
    assert sp.ael_on and abs(sp.p_ael_ref_pu - 0.5) <= lim.ramp_step_pu + 1e-12
    monkeypatch.undo()
    assert sched.step(st, fc).status == "optimal"      # recovers (cold start)


def test_nlp_built_once(params, wind, monkeypatch):
    import casadi as ca

    sched = NMPCScheduler(params, DT, horizon_s=4.0)

    def no_build(*args, **kwargs):
        raise AssertionError("nlpsol called after construction")

    monkeypatch.setattr(ca, "nlpsol", no_build)
    st = PlantState(0.0, 1.0, 0.5, True, wind[0])
    for k in range(3):
        sp = sched.step(st, perfect_forecast(wind, k, sched.n_horizon))
        assert sp.status == "optimal"
        st = PlantState((k + 1) * DT, st.omega_pu, sp.p_ael_ref_pu, True, wind[k + 1])


def test_on_off_rule(params):
    sched = NMPCScheduler(params, DT, horizon_s=4.0)
    n, lim = sched.n_horizon, sched.limits
    calm = sched.step(PlantState(0.0, 0.72, 0.0, False, 4.0), np.full(n, 4.0))
    assert not calm.ael_on and calm.p_ael_ref_pu == 0.0 and "below P_min" in calm.message
    sp = sched.step(PlantState(0.0, 1.0, 0.0, False, 10.0), np.full(n, 10.0))
    assert sp.ael_on and lim.p_min_pu - 1e-9 <= sp.p_ael_ref_pu <= lim.startup_pu + 1e-9


def test_options_are_checked(params):
    with pytest.raises(SchedulerError, match="solver"):
        NMPCScheduler(params, DT, horizon_s=1.0, solver="snopt")
    with pytest.raises(SchedulerError, match="pitch_model"):
        NMPCScheduler(params, DT, horizon_s=1.0, pitch_model="cp")
    with pytest.raises(SchedulerError, match="unknown option"):
        NMPCScheduler(params, DT, horizon_s=1.0, terminal="cost")
