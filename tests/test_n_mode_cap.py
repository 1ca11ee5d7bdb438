"""The N-mode cap: the MSC reference held at what the stack absorbs at its rating.

Against independent numbers: the cap is the DFIG power whose chain-loss output is the stack's
rating (the inverse checked through the forward loss map) and the same boundary at which the
eq. (10) test switches N -> E; a fitted electrolyzer/turbine-ratio 0.6 set kept in N-mode above
the stack's rating holds the bus in its band (without the cap the same run trips on
overvoltage); on a ratio-1 set and with mode switching off (paper case 3) the runs are bitwise
those of a loop built without the cap. And the E -> N rule that goes with it: no return to
N-mode while the rotor sheds power at its speed limit.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from swse_opt import load_params, load_scenario, simulate
from swse_opt.components.chain_losses import ael_power_from_dfig_pu
from swse_opt.simulation import local_control, supervisor
from swse_opt.simulation.run import build_stepper
from swse_opt.steady.modes import ael_limits_pu, mode_conditions, n_mode_cap_pu
from swse_opt.wind import step_wind

FITTED_06 = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / \
    "fitted-e70-2300-ael06.toml"


def _without_cap(monkeypatch):
    """Build loops as they were before the cap (``n_mode_cap_pu`` -> None everywhere)."""
    for mod in (supervisor, local_control):
        monkeypatch.setattr(mod, "n_mode_cap_pu", lambda p: None)


@pytest.mark.parametrize("name", ["paper-1p5mw-ael60", "realistic-1p5mw-ael60", str(FITTED_06)],
                         ids=["paper-ael60", "realistic-ael60", "fitted-e70-2300-ael06"])
def test_cap_is_the_stack_rating_and_the_n_to_e_boundary(name):
    """Chain losses forward at the cap give the stack's rating; just below the cap N-mode is
    allowed, just above it ``above_rated`` holds; E -> N (hysteresis) needs less than the cap."""
    p = load_params(name)
    cap = n_mode_cap_pu(p)
    rated = ael_limits_pu(p)[1]
    assert cap is not None and cap < p.turbine.P_track_max
    assert float(ael_power_from_dfig_pu(cap, p.losses)) == pytest.approx(rated, rel=1e-12)
    assert "above_rated" not in mode_conditions(cap * (1 - 1e-9), p, ramp_limited=False)
    assert "above_rated" in mode_conditions(cap * (1 + 1e-9), p, ramp_limited=False)
    assert "above_rated" in mode_conditions(cap * (1 - 1e-9), p, ramp_limited=False,
                                            margin_pu=p.supervisor.hysteresis)


@pytest.mark.parametrize("name", ["paper-1p5mw", "realistic-1p5mw", "paper-1p5mw-slootweg"])
def test_no_cap_where_the_stack_takes_the_whole_turbine(name):
    """Ratio-1 sets: the stack's rating through the losses is above the tracking maximum."""
    p = load_params(name)
    rated = ael_limits_pu(p)[1]
    assert float(ael_power_from_dfig_pu(p.turbine.P_track_max, p.losses)) < rated
    assert n_mode_cap_pu(p) is None


def test_n_mode_above_the_stack_rating_holds_the_bus(monkeypatch):
    """Fitted E-70/2300 with a 0.6 x stack: at rated in E-mode (13 m/s) a lull (8 m/s at 1 s)
    brings E -> N, then 14 m/s from 1.6 s while the minimum dwell (raised to 4 s so that the
    window is long) keeps N-mode; no eq. (8) ramp limit (case 4's setting), so the MSC follows
    the MPPT power at once. That power rises above the cap; the MSC reference stays at it, the
    stack at or below its rating and U_ac in [U_min, U_max]. Without the cap (the loop built as
    before) the reference follows the MPPT power past what the stack absorbs and the bus trips
    on overvoltage before the dwell ends (measured: at 4.62 s)."""
    p = load_params(str(FITTED_06))
    p = replace(p, supervisor=replace(p.supervisor, dwell=4.0))
    cap = n_mode_cap_pu(p)
    sc = replace(load_scenario("case4").with_wind(step_wind([13.0, 8.0, 14.0], [1.0, 1.6], 5.5)),
                 t_end=5.5, initial={})

    def run(stepper=None):
        r = simulate(p, sc, stepper=stepper)
        e_to_n = [e.t_s for e in r.events if e.kind == "mode" and e.detail.startswith("E->N")]
        assert e_to_n and e_to_n[0] < 1.6
        n = (r.signals["sup_mode_e"] < 0.5) & (r.t_s > 1.6)
        return r, n

    r, n = run()
    s = r.signals
    binding = n & (s["p_mppt_pu"] > cap)
    assert binding.sum() * p.supervisor.sample > 0.5          # the cap binds for over 0.5 s
    assert not r.tripped
    assert np.max(s["p_ref_pu"][n]) <= cap + 1e-9
    u = s["u_ac_pu"][n]
    assert np.min(u) >= p.grid.U_min / p.grid.U_rated
    assert np.max(u) <= p.grid.U_max / p.grid.U_rated
    assert np.max(s["p_ael_pu"][n]) <= ael_limits_pu(p)[1] * (1 + 1e-6)

    _without_cap(monkeypatch)
    r0, _ = run(build_stepper(p, cache=False))
    assert [e.detail for e in r0.events_of("trip")] == ["overvoltage"]


def test_no_e_to_n_while_the_rotor_sheds_power_at_its_limit():
    """Same set in E-mode at 13 m/s (rotor at omega_C, pitch 8.5 deg); a short lull (11.5 m/s
    from 1 s to 1.4 s) dips the speed by less than the omega_max flag's 2 % hysteresis with the
    pitch still above fine. On the region-2 1/2 torque line the MPPT power at the measured speed
    then falls below the E -> N threshold (eqs. 8-9 hold with the hysteresis, checked here on
    the recorded samples), yet the wind offers more than the stack takes: no mode change."""
    p = load_params(str(FITTED_06))
    sc = replace(load_scenario("case2").with_wind(step_wind([13.0, 11.5, 13.0], [1.0, 1.4], 4.0)),
                 t_end=4.0, initial={})
    r = simulate(p, sc)
    s = r.signals
    eqs_hold = np.array([not mode_conditions(pm, p, ramp_limited=False,
                                             margin_pu=p.supervisor.hysteresis)
                         for pm in s["p_mppt_pu"]])
    assert eqs_hold.sum() * p.supervisor.sample > 0.2
    assert np.min(s["omega_pu"]) > 0.98 * p.turbine.omega_C
    assert np.min(s["beta"][eqs_hold]) > p.turbine.pitch_min + 0.5
    assert not r.events_of("mode") and not r.tripped


@pytest.mark.parametrize("case", ["case1", "case3"])
def test_ratio_one_and_case_3_bitwise_unchanged(case, monkeypatch):
    """Case 1 (ratio-1 set) and case 3 (ratio 0.6, mode switching off: its overvoltage trip
    is the paper's finding) are bitwise the runs of a loop built without the cap."""
    res = simulate(None, case)
    assert np.array_equal(res.signals["sup_p_msc_max"], res.signals["sup_p_lim"])
    _without_cap(monkeypatch)
    p = load_params(load_scenario(case).params)
    ref = simulate(None, case, stepper=build_stepper(p, cache=False))
    for k in ("omega_pu", "p_dfig_pu", "u_ac_pu", "p_ael_pu", "beta"):
        assert np.array_equal(res.signals[k], ref.signals[k]), k
    assert [(e.t_s, e.kind, e.detail) for e in res.events] == \
        [(e.t_s, e.kind, e.detail) for e in ref.events]
    if case == "case3":
        assert [e.detail for e in res.events_of("trip")] == ["overvoltage"]
