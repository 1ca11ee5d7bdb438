"""The paper's five case studies and the simulator's contracts."""

import numpy as np
import pytest

from swse_opt import ScenarioError, SimulationError, load_scenario, simulate
from swse_opt.errors import InputError
from swse_opt.simulation import Stepper, build_closed_loop
from swse_opt.wind import constant_wind


@pytest.fixture(scope="module")
def runs():
    return {k: simulate(None, f"case{k}") for k in range(1, 6)}


def _at(res, t):
    return int(np.argmin(np.abs(res.t_s - t)))


def test_case1_calibration_target_is_held_in_the_closed_loop(runs):
    """Calibration target, not a reproduced result: the default set's radius, gear ratio and
    chain-loss coefficients were fitted (calibrate_turbine, [losses] c0/c1) so that the steady
    point at 9 m/s gives 0.48 pu DFIG / 0.40 pu AEL (paper case 1). This checks that the closed
    loop settles on that fitted point."""
    s = runs[1].signals
    i = _at(runs[1], 2.9)
    paper = load_scenario("case1").paper
    assert s["p_dfig_pu"][i] == pytest.approx(paper["p_dfig_9_pu"], abs=1e-3)
    assert s["p_ael_pu"][i] == pytest.approx(paper["p_ael_9_pu"], abs=1e-3)


def test_case1_tracking_voltage_and_losses(runs):
    r = runs[1]
    s = r.signals
    # P_AEL follows P_DFIG less the chain losses, every sample
    np.testing.assert_allclose(s["p_ael_pu"], s["p_dfig_pu"] - s["p_loss_pu"], atol=0.01)
    for t_step in (3.0, 7.0):   # U_ac back within 1 % within 1 s of each step (measured 0.73 %)
        late = (r.t_s >= t_step + 1.0) & (r.t_s < t_step + 3.0)
        assert np.all(np.abs(s["u_ac_pu"][late] - 1.0) <= 0.01)
    assert not r.events_of("mode") and not r.tripped


def test_case2(runs):
    r = runs[2]
    s = r.signals
    # ramp-limited: not settled in the first 3 s
    assert s["p_dfig_pu"][_at(r, 3.0)] < s["p_mppt_pu"][_at(r, 3.0)] - 0.05
    assert np.max(np.abs(np.diff(s["p_dfig_pu"]) / np.diff(r.t_s))) <= 0.05 * 1.05
    lim = [e.t_s for e in r.events if e.detail == "omega_max"]
    # regression band around what the model gives (4.15 s; the paper's 5.3 s is reported by
    # compare_with_paper, not tested: the timing depends on the undocumented initial state)
    assert lim and lim[0] == pytest.approx(4.15, abs=0.05)
    # the pole-placement pitch loop (zeta 0.7, omega_n 1.66 rad/s on this light rotor) lets the
    # speed overshoot the limit by 2.1 % (1.2255 pu; the hand-tuned 800 deg/pu loop: < 1 %)
    assert np.max(s["omega_pu"]) <= 1.2 * 1.025 and np.max(s["beta"]) > 0.5  # pitch acts
    assert np.all(np.abs(s["u_ac_pu"] - 1.0) <= 0.02)
    assert not r.tripped


def test_case3_overvoltage_trip(runs):
    r = runs[3]
    kinds = [(e.kind, e.detail) for e in r.events]
    assert ("limit", "p_ael_rated") in kinds and ("trip", "overvoltage") in kinds
    trip = r.events_of("trip")[0].t_s
    # regression bands around what the model gives (rating at 4.08 s, trip at 4.39 s)
    rated = [e.t_s for e in r.events if e.detail == "p_ael_rated"][0]
    assert rated == pytest.approx(4.08, abs=0.05)
    assert trip == pytest.approx(4.39, abs=0.05)
    before = r.t_s < trip
    assert np.max(r.signals["p_ael_pu"]) <= 0.6 * 1.01
    assert np.max(r.signals["u_ac_pu"][before]) > 1.1
    assert not r.events_of("mode")


def test_case4_modes(runs):
    r = runs[4]
    modes = r.events_of("mode")
    assert [e.detail.split(":")[0] for e in modes] == ["N->E", "E->N"]
    t_ne, t_en = modes[0].t_s, modes[1].t_s
    # N -> E is the calibration target of J_turbine (paper 3.8 s, test_inertia_calibration);
    # E -> N is a regression band around what the model gives (5.80 s; paper 6.7 s)
    assert t_ne == pytest.approx(load_scenario("case4").paper["n_to_e_s"], abs=0.015)
    assert t_en == pytest.approx(5.80, abs=0.05)
    inside = (r.t_s > t_ne + 0.5) & (r.t_s < t_en)
    u = r.signals["u_ac_pu"][inside]
    assert np.all(u >= 1.0) and np.all(u <= 1.1)
    assert not r.tripped


def test_case5_stochastic(runs, params60):
    r = runs[5]
    assert len(r.events_of("mode")) >= 3 and not r.tripped
    u = r.signals["u_ac_pu"]
    g = params60.grid
    assert np.all(u <= g.U_max / g.U_rated) and np.all(u >= g.U_min / g.U_rated)
    assert np.max(r.signals["p_ael_pu"]) <= 0.6 * 1.01
    assert r.summary()["h2_kg"] > 0.05


def test_hydrogen_is_integrated_faraday(runs):
    """h2 state = time integral of the stack current through Faraday's law (trapezoid check)."""
    r = runs[1]
    i = sum(r.signals[f"i_L{k}"] for k in range(1, 5))
    j = i / 1.2
    eta = (j / 10) ** 2 / (250 + (j / 10) ** 2) * 0.98
    rate = eta * 160 * i * 2.01588e-3 / (2 * 96485.33212)
    h2 = np.concatenate([[0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(r.t_s))])
    np.testing.assert_allclose(r.signals["h2_kg"], h2, rtol=1e-3, atol=1e-7)


def test_flat_run_stays_flat(params):
    from dataclasses import replace

    sc = replace(load_scenario("case1"), wind=constant_wind(9.0, 5.0))
    r = simulate(params, sc, t_end=5.0)
    for key in ("omega_pu", "p_dfig_pu", "u_ac_pu", "p_ael_pu"):
        assert np.ptp(r.signals[key]) < 1e-7, key


@pytest.mark.slow
def test_rk_matches_cvodes_reference():
    r1 = simulate(None, "case4")
    r2 = simulate(None, "case4", method="cvodes")
    for key in ("omega_pu", "p_dfig_pu", "u_ac_pu", "p_ael_pu"):
        assert np.max(np.abs(r1.signals[key] - r2.signals[key])) < 1e-4, key
    assert [e.t_s for e in r1.events] == [e.t_s for e in r2.events]


def test_to_pandas_columns(runs):
    df = runs[4].to_pandas()
    assert list(df.columns[:12]) == ["t_s", "v_wind_mps", "omega_pu", "beta_deg", "p_mech_pu",
                                     "p_mppt_pu", "p_dfig_pu", "p_ael_pu", "u_ac_pu", "f_hz",
                                     "mode", "h2_kg"]
    assert set(df["mode"]) == {"N", "E"}
    assert df["h2_kg"].is_monotonic_increasing


def test_params_override_and_t_end(params60):
    r = simulate(params60, "case1", t_end=4.0)
    assert r.params_name == "paper-1p5mw-ael60" and r.t_s[-1] == pytest.approx(4.0)
    long = simulate(None, "case1", t_end=12.0)   # step wind: holds its last level
    assert long.t_s[-1] == pytest.approx(12.0) and long.signals["v_wind_mps"][-1] == 9.0
    short5 = load_scenario("case5").wind
    longer = load_scenario("case5").wind_for(60.0)
    assert longer.covers(60.0)
    np.testing.assert_allclose(longer.at(short5.t_s), short5.v_mps, atol=1e-12)


@pytest.mark.parametrize("rows, t_end, text", [
    ("0,9\n5,10\n", 8.0, "ends at t = 5 s, before t_end = 8 s"),
    ("100,9\n101,9.5\n103,10\n", 3.0, "starts at t = 100 s"),   # issue 11 (h)
])
def test_measured_wind_must_cover(rows, t_end, text, tmp_path):
    """A measured wind must span [0, t_end]; the message says which end is missing."""
    from swse_opt.wind import load_wind_csv

    f = tmp_path / "w.csv"
    f.write_text("t_s,v_mps\n" + rows)
    sc = load_scenario("case1").with_wind(load_wind_csv(f))
    with pytest.raises(InputError, match=text):
        simulate(None, sc, t_end=t_end)


def test_integrator_failure_keeps_partial(params):
    """A state turning non-finite at 0.51 s (injected into the sample map) raises
    SimulationError naming time and state, with the result up to 0.50 s kept."""
    from dataclasses import replace

    import casadi as ca

    st = Stepper.build(build_closed_loop(params), params.supervisor.sample)
    z, t, v, fl, ext = st.loop.mx_in()
    zn, y = st.loop(z, t, v, fl, ext)
    bad = ca.Function("bad", [z, t, v, fl, ext],
                      [ca.vertcat(ca.if_else(t > 0.505, np.nan, zn[0]), zn[1:]), y])
    with pytest.raises(SimulationError) as exc:
        simulate(params, "case1", stepper=replace(st, loop=bad))
    assert exc.value.t_s == pytest.approx(0.51) and "omega" in exc.value.states
    assert exc.value.partial is not None and exc.value.partial.t_s[-1] == pytest.approx(0.5)
    assert not exc.value.partial.success


def test_bad_scenario(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('params = "paper-1p5mw"\nt_end = 5.0\nbogus = 1\n[wind]\nkind = "steps"\n'
                 'levels = [9.0]\ntimes = []\n')
    with pytest.raises(ScenarioError, match="s.toml: bogus"):
        load_scenario(f)
    f.write_text('params = "paper-1p5mw"\nt_end = 5.0\n[wind]\nkind = "gust"\n')
    with pytest.raises(ScenarioError, match="kind"):
        load_scenario(f)
    with pytest.raises(ScenarioError, match="case1"):
        load_scenario("nope")


def test_summary_energy_matches_integrated_state(runs):
    """Trapezoid of the sampled DFIG power (summary) against the integrated state e_dfig."""
    r = runs[4]
    s = r.summary()
    assert s["e_dfig_mwh"] == pytest.approx(r.signals["e_dfig"][-1] * 1.5 / 3600.0, rel=1e-4)
    assert 0 < s["e_ael_mwh"] < s["e_dfig_mwh"]


def test_compare_with_paper_reads_the_scenarios_paper_tables(runs):
    """The paper's numbers come from the scenarios' [paper] tables (one place), every entry of
    them is compared, and the measured values agree with the events and signals read here."""
    from swse_opt.studies.cases import CALIBRATION_TARGETS, compare_with_paper

    df = compare_with_paper(results=runs)
    for k in range(1, 6):
        sc = load_scenario(f"case{k}")
        rows = df[df.case == k]
        assert set(sc.paper) <= set(rows.key), k          # nothing of the paper left out
        for key, ref in sc.paper.items():
            assert rows.set_index("key").paper[key] == ref
    by = df.set_index(["case", "key"]).swse_opt
    r4 = runs[4].events_of("mode")
    assert by[4, "n_to_e_s"] == r4[0].t_s and by[4, "e_to_n_s"] == r4[1].t_s
    assert by[5, "mode_changes"] == len(runs[5].events_of("mode"))
    assert by[5, "h2_kg"] == runs[5].summary()["h2_kg"]
    assert by[3, "trip"] == runs[3].events_of("trip")[0].t_s
    marked = {(int(c), k) for c, k in df[df.calibration_target][["case", "key"]].values}
    assert marked == {(c, k) for c, keys in CALIBRATION_TARGETS.items() for k in keys}
    # the calibration targets are met: fitted by construction
    paper = df.set_index(["case", "key"]).paper
    for k, key in marked:
        assert by[k, key] == pytest.approx(paper[k, key], rel=0.005), (k, key)


def test_compare_with_paper_short_runs_give_nan_not_end_values():
    """A run shortened before a quantity's time reports NaN, not the value at the run's end."""
    from swse_opt.studies.cases import case_metrics

    m = case_metrics(1, simulate(None, "case1", t_end=4.0))
    assert m["p_dfig_9_pu"] == pytest.approx(0.48, abs=1e-3)
    assert np.isnan(m["p_dfig_11_pu"]) and np.isnan(m["omega_11_pu"])


def test_inertia_calibration_reproduces_the_parameter_set(params60):
    """Calibration target: J_turbine of the default set is what calibrate_inertia finds for
    the paper's case-4 N -> E at 3.8 s (its source string names the function); the switching
    time grows with the inertia, and the MATLAB example's inertia gives no switch at all."""
    from swse_opt.studies.calibration import calibrate_inertia, case4_n_to_e_s

    target = load_scenario("case4").paper["n_to_e_s"]
    j = calibrate_inertia(params60, bracket=(200.0, 400.0), xtol=0.05)
    assert j == pytest.approx(params60.drivetrain.J_turbine, abs=0.2)
    assert case4_n_to_e_s(params60, j) == pytest.approx(target, abs=1e-3)
    t = [case4_n_to_e_s(params60, jj) for jj in (200.0, 300.0, 400.0)]
    assert t[0] < t[1] < t[2]
    assert np.isnan(case4_n_to_e_s(params60, 1313.0))


def test_turbine_calibration_reproduces_the_parameter_set(params):
    """Calibration target: R and the gear ratio of the default set are what calibrate_turbine
    finds for the paper's 0.48 pu at 9 m/s (case 1) with the generator at 0.9 pu."""
    from swse_opt.studies.calibration import calibrate_turbine

    start = params.replace(turbine__R=30.0, turbine__gear_ratio=40.0)
    R, N = calibrate_turbine(start)
    assert R == pytest.approx(params.turbine.R, abs=1e-3)
    assert N == pytest.approx(params.turbine.gear_ratio, abs=1e-3)


def test_committed_case_table_is_what_the_model_gives_now(runs):
    """``benchmarks/results/cases.json`` (the source of the docs' and README's case tables) holds
    the numbers the current model gives on both the paper and the realistic sets: a change in the
    plant that moves a case fails here until ``python benchmarks/studies.py cases`` is rerun."""
    import json
    import math
    from pathlib import Path

    from swse_opt.studies.cases import REALISTIC, compare_with_paper

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "cases.json"
    rows = json.loads(path.read_text())["rows"]
    now = (compare_with_paper(results=runs), compare_with_paper(sets=REALISTIC))
    assert len(rows) == len(now[0]) == len(now[1])
    for row, (_, a), (_, b) in zip(rows, now[0].iterrows(), now[1].iterrows(), strict=True):
        assert row[0] == a["case"], row
        for stored, fresh in ((row[3], a["swse_opt"]), (row[4], b["swse_opt"])):
            if stored is None:
                assert math.isnan(fresh), (row, fresh)
            else:
                assert fresh == pytest.approx(stored, rel=1e-6, abs=1e-9), (row, fresh)
