"""What a new user meets: every shipped set runs every shipped case, paths, messages, errors.

Regression tests of issue 11's bugs (b), (c), (d), (h), (i), (k) (the late-starting wind of (h) is in
``test_simulation.py``); the output and CLI bugs
(e), (f), (g) are in ``test_cli_outputs.py``.
"""

import numpy as np
import pytest

from swse_opt import (
    InputError,
    SchedulerError,
    SwseError,
    list_param_sets,
    list_scenarios,
    load_params,
    load_scenario,
    simulate,
)
from swse_opt.simulation import Stepper, build_closed_loop
from swse_opt.steady import operating_point, operating_points, pu_curves

_STEPPERS = {}


def _stepper(name):
    if name not in _STEPPERS:
        p = load_params(name)
        _STEPPERS[name] = (p, Stepper.build(build_closed_loop(p), p.supervisor.sample))
    return _STEPPERS[name]


@pytest.mark.parametrize("case", list_scenarios())
@pytest.mark.parametrize("params", list_param_sets())
def test_every_shipped_set_runs_every_shipped_case(params, case):
    """(b) Each parameter set starts every case from a steady state and runs it to the end.

    A start at constant wind (no ``[initial]`` override) must stay put for the first 0.5 s:
    the initial state is an equilibrium of the closed loop, not merely a nearby point.
    """
    p, st = _stepper(params)
    sc = load_scenario(case)
    res = simulate(p, sc, stepper=st)
    assert res.success and res.complete
    assert res.t_s[-1] == pytest.approx(sc.t_end)
    for key in ("omega_pu", "p_dfig_pu", "p_ael_pu", "u_ac_pu", "h2_kg"):
        assert np.all(np.isfinite(res[key])), key
    if not res.tripped:   # after a trip the de-energised stack current decays through ~0 A
        assert np.all(np.diff(res["h2_kg"]) >= -1e-12)
    head = res.t_s <= 0.5
    if not sc.initial and np.ptp(res["v_wind_mps"][head]) == 0.0:
        for key in ("omega_pu", "p_dfig_pu", "p_ael_pu", "u_ac_pu"):
            assert np.ptp(res[key][head]) < 1e-6, key


def test_scenario_paths_resolve_against_the_scenario_file(tmp_path, monkeypatch):
    """(c) ``params`` and ``[wind] file`` are both relative to the scenario's folder."""
    folder = tmp_path / "project"
    folder.mkdir()
    (folder / "my_plant.toml").write_text('extends = "paper-1p5mw-ael60"\n'
                                          'description = "my plant"\n')
    (folder / "wind.csv").write_text("t_s,v_mps\n0,9\n1,9\n2,9.5\n")
    (folder / "sc.toml").write_text('params = "my_plant.toml"\nt_end = 2.0\n'
                                    '[wind]\nkind = "csv"\nfile = "wind.csv"\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sc = load_scenario(folder / "sc.toml")
    assert sc.params == str(folder / "my_plant.toml")
    res = simulate(None, sc)
    assert res.params_name == "my_plant" and res.success
    assert load_params(sc.params).electrolyzer.P_rated == load_params(
        "paper-1p5mw-ael60").electrolyzer.P_rated


def test_scenario_builtin_params_name_unchanged():
    assert load_scenario("case4").params == "paper-1p5mw-ael60"


def test_pu_curves_legend_duty_is_the_table_duty():
    """(d) The Fig. 5 N-mode curves use the operating point's duty (after chain losses), and
    each curve passes through the operating point's electrolyzer power at 1 pu."""
    p = load_params("paper-1p5mw")
    winds = [9.0, 11.0, 12.0]
    table = operating_points(p, winds)
    curves = pu_curves(p, winds, u_grid=np.array([0.9, 1.0, 1.1]))
    assert curves["duty_n"] == pytest.approx(list(table["duty"]), rel=1e-12)
    for v, p_ael in zip(winds, table["p_ael_pu"], strict=True):
        assert curves["ael_n"][v][1] == pytest.approx(p_ael, rel=1e-9)


@pytest.mark.parametrize("t_end", [-5, 0, float("nan")])
def test_schedule_non_positive_t_end_is_named(t_end):
    """(h) ``schedule(t_end=-5)`` names t_end, not "wind series shorter than one step"."""
    from swse_opt.scheduling.api import schedule

    with pytest.raises(SchedulerError, match="t_end must be a positive number"):
        schedule(case=5, t_end=t_end, bound=False)


@pytest.mark.parametrize("v", [-5.0, float("nan"), float("inf")])
def test_operating_point_bad_wind_is_a_swse_error(v):
    """(i) Bad input to the API raises a SwseError subclass (still a ValueError)."""
    with pytest.raises(SwseError, match="wind speed"):
        operating_point(load_params("paper-1p5mw"), v)
    with pytest.raises(ValueError):
        operating_point(load_params("paper-1p5mw"), v)


@pytest.mark.parametrize("kwargs, text", [
    ({"t_end": -5}, "t_end must be a positive"),
    ({"t_end": float("nan")}, "t_end must be a positive"),
    ({"fidelity": "exact"}, "fidelity"),
    ({"method": "euler"}, "method"),
    ({"chunk": 0}, "chunk"),
])
def test_simulate_bad_arguments_are_swse_errors(kwargs, text):
    with pytest.raises(SwseError, match=text):
        simulate(None, "case1", **kwargs)


def test_operating_point_bad_mode_is_a_swse_error():
    with pytest.raises(InputError, match="mode"):
        operating_point(load_params("paper-1p5mw"), 9.0, mode="X")


def test_pitch_stays_in_the_actuator_range_and_its_panel_is_readable():
    """(k) Case 4 never pitches: beta is exactly pitch_min (no -4e-35 deg), and the panel is
    drawn over at least 1 deg instead of an axis scaled by 1e-35."""
    p = load_params("paper-1p5mw-ael60")
    res = simulate(p, "case4")
    beta = res["beta"]
    assert beta.min() >= p.turbine.pitch_min and beta.max() <= p.turbine.pitch_max
    assert res.to_pandas()["beta_deg"].min() >= p.turbine.pitch_min
    fig = res.plot()
    ax_beta = fig.axes[3]
    lo, hi = ax_beta.get_ylim()
    assert hi - lo >= 1.0 - 1e-12
    assert ax_beta.yaxis.get_offset_text().get_text() == ""
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_initial_state_polish_reaches_the_tolerance():
    """(b) The Slootweg set's case-5 start (11.18 m/s) was rejected at a residual of 9.6e-5:
    the polished root meets 1e-6: one 10 ms sample from it leaves the rotor speed where it is,
    and the DFIG delivers the MPPT power (N-mode)."""
    from swse_opt.simulation.run import _inputs_vector, initial_state

    p, st = _stepper("paper-1p5mw-slootweg")
    v0 = float(load_scenario("case5").wind.at(0.0))
    x0, inp = initial_state(st.model, p, v0, "N")
    y = dict(zip(st.model.component.y,
                 np.asarray(st.outputs(x0, _inputs_vector(v0, inp))).ravel(), strict=True))
    x1, _ = st.step(x0, _inputs_vector(v0, inp))
    k = st.model.component.x.index("omega")
    assert float(x1[k]) == pytest.approx(x0[k], abs=1e-8)
    assert y["p_dfig_pu"] == pytest.approx(y["p_mppt_pu"], rel=1e-6)
