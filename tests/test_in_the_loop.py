"""Schedulers driving the closed-loop simulator."""

import numpy as np
import pytest

from swse_opt import load_scenario
from swse_opt.scheduling import GreedyScheduler
from swse_opt.scheduling.in_the_loop import compare_in_the_loop, run_in_the_loop
from swse_opt.steady import ramp_limit_pu_s


@pytest.fixture(scope="module")
def greedy_case5(params60):
    return run_in_the_loop(params60, load_scenario("case5").wind, GreedyScheduler(params60))


def test_simulated_plant_follows_the_setpoints(greedy_case5, params60):
    r = greedy_case5
    sim = r.simulation
    assert not sim.tripped
    # one second after each decision the electrolyzer power matches it (command lag ~20 ms)
    for t, sp in zip(r.t_setpoint_s[:-1], r.setpoints[:-1], strict=True):
        k = int(np.argmin(np.abs(sim.t_s - (t + 0.99))))
        target = sp.p_ael_ref_pu if sp.ael_on else 0.0
        assert sim.signals["p_ael_pu"][k] == pytest.approx(target, abs=5e-3)
    g = params60.grid
    assert np.all(sim.signals["u_ac_pu"] <= g.U_max / g.U_rated)
    assert np.all(sim.signals["u_ac_pu"] >= g.U_min / g.U_rated)


def test_setpoints_respect_the_ramp(greedy_case5, params60):
    p = np.array([sp.p_ael_ref_pu if sp.ael_on else 0.0 for sp in greedy_case5.setpoints])
    on = np.array([sp.ael_on for sp in greedy_case5.setpoints])
    both_on = on[1:] & on[:-1]
    assert np.all(np.abs(np.diff(p))[both_on] <= ramp_limit_pu_s(params60) * 1.0 + 1e-9)


def test_comparison_table(params60):
    w = load_scenario("case5").wind
    df = compare_in_the_loop(params60, w, [GreedyScheduler(params60)], t_end=10.0)
    assert list(df["method"]) == ["paper N/E logic", "greedy"]
    assert (df["h2_kg"] > 0).all()
    for col in ("u_ac_min_pu", "u_ac_max_pu", "limits", "tripped", "ael_starts"):
        assert col in df.columns


def test_step_must_be_a_multiple_of_the_sample(params60):
    with pytest.raises(ValueError, match="multiple"):
        run_in_the_loop(params60, load_scenario("case5").wind,
                        GreedyScheduler(params60, dt_s=0.015))
