"""Tuning from the exact linearization: loop plants against hand-derived transfer functions,
the generic rules against their textbook forms, the loop closed on its plant against the whole
linearized closed loop, margins against python-control, to_toml round trip, bad targets, the
nonlinear verification and the CLI."""

import math

import control as ct
import numpy as np
import pytest

from swse_opt import load_params
from swse_opt.cli import main
from swse_opt.components.rectifier import dc_per_ac
from swse_opt.control import (
    LOOPS,
    imc_pi,
    linearize,
    loop_margins,
    loop_plant,
    pitch_plant,
    second_order_pi,
    symmetric_optimum_pi,
    tune,
    verify,
)
from swse_opt.control.rules import (
    pi_crossover_pm,
    pi_imc,
    pi_pidtune,
    pi_pole_placement,
    pi_symmetric_optimum,
)
from swse_opt.errors import SwseError

RED = LOOPS["reduced"]


def _freq(sys):
    return lambda w: np.asarray(sys(1j * np.asarray(w, dtype=float))).ravel()


@pytest.fixture(scope="module")
def tuned():
    return tune("paper-1p5mw")


def test_current_plant_is_the_hand_derived_integrator(params60):
    """With the controller's feed-forward (u_stack + R i)/u_dc2 the PI sees the paralleled
    inductor alone, U_in/((L/N) s), times 1 + P R_int/u_stack^2 from the power reference
    i_ref = P/u_stack(i): derived by hand from the averaged buck and the paper's E + R i stack."""
    pl = loop_plant(params60, RED["ipbc_current"], 12.5, "E")
    x = dict(zip(pl.ss.state_labels, pl.x_op[[list(_names(params60)).index(n)
                                                for n in pl.ss.state_labels]], strict=True))
    b, e = params60.buck, params60.electrolyzer
    L_eq = b.L_phase / (b.groups * b.phases_per_group)
    i = sum(x[f"i_L{k + 1}"] for k in range(b.groups))
    u_s = e.E_rev + e.R_int * i
    P = u_s * i
    k = x["u_dc2"] / L_eq * (1 + P * e.R_int / u_s ** 2)
    w = np.array([10.0, 100.0, 1000.0, 1e4])
    np.testing.assert_allclose(pl.freqresp(w), -k / (1j * w), rtol=2e-3)


def _names(p):
    from swse_opt.simulation import build_closed_loop

    return build_closed_loop(p).component.x


def test_voltage_plant_matches_the_hand_derived_buck(params):
    """Duty -> u_dc2 of the averaged buck on a constant-power rectifier node, derived by hand:
    C s du = -(P/u^2 + c0 P_b/U_b^2) du - D di - I dd, (L s + R + R_int) di = D du + U dd."""
    pl = loop_plant(params, RED["ipbc_voltage"], 9.0, "N")
    names = list(_names(params))
    x = dict(zip(names, pl.x_op, strict=True))
    b, e, lo = params.buck, params.electrolyzer, params.losses
    N = b.groups * b.phases_per_group
    L, R = b.L_phase / N, b.R_L / N + e.R_int
    U = x["u_dc2"]
    i = sum(x[f"i_L{k + 1}"] for k in range(b.groups))
    D = (e.E_rev + e.R_int * i + b.R_L / N * i) / U
    p_dc = x["p_dfig"] - (lo.c1 * x["p_dfig"] + lo.c2 * x["p_dfig"] ** 2)
    U_b = dc_per_ac(params.rectifier.form) * params.grid.U_rated
    g = p_dc * params.P_base / U ** 2 + lo.c0 * params.P_base / U_b ** 2
    s = 1j * np.array([5.0, 50.0, 300.0, 2000.0])
    G = -(i * (L * s + R) + D * U) / ((b.C_in * s + g) * (L * s + R) + D * D)
    np.testing.assert_allclose(pl.freqresp(s.imag), G, rtol=0.02)


def test_pitch_plant_entries_are_the_rotor_derivatives(params):
    """The exact loop plant's rotor row equals the hand plant of pitch_plant (aerodynamic
    derivatives at omega_C with the DFIG power held) at the same point."""
    pl = loop_plant(params, RED["pitch"], 14.0)
    names = list(_names(params))
    p_dfig = pl.x_op[names.index("p_dfig")]
    u_ac = pl.x_op[names.index("u_dc2")] / (dc_per_ac(params.rectifier.form) * params.grid.U_rated)
    beta, A, B = pitch_plant(params, 14.0, p_dfig, u_ac)
    lab = pl.ss.state_labels
    iw, ib = lab.index("omega"), lab.index("beta")
    assert pl.x_op[names.index("beta")] == pytest.approx(beta, abs=1e-6)
    assert pl.ss.A[iw, ib] == pytest.approx(B, rel=1e-6)
    assert pl.ss.A[iw, iw] == pytest.approx(A, rel=1e-6, abs=1e-9)


def test_rules_reduce_to_their_textbook_forms():
    L_h, R, alpha = 0.17e-3, 2.9e-3, 2 * math.pi * 300
    kp, ki, note = pi_imc(_freq(ct.tf([-1.0], [L_h, R])), alpha)    # error = ref - current
    assert (kp, ki) == pytest.approx(imc_pi(L_h, R, alpha), rel=1e-9) and note == ""
    K, C, T, a = 1.5, 10e-3, 1e-3, 3.0
    plant = ct.tf([-K], [C * T, C, 0])              # sign: more output lowers the error
    kp, ki, wc = pi_symmetric_optimum(_freq(plant), a)
    assert (kp, ki) == pytest.approx(symmetric_optimum_pi(K, C, T, a), rel=1e-6)
    assert wc == pytest.approx(1 / (a * T), rel=1e-6)
    A, B, zeta, wn = 0.12, -0.025, 0.7, 0.6
    P = ct.tf([B], [1.0, -A])
    kp, ki = pi_pole_placement(lambda s: complex(P(s)), zeta, wn)
    assert (kp, ki) == pytest.approx(second_order_pi(A, B, zeta, wn), rel=1e-9)
    kp, ki, pm = pi_crossover_pm(_freq(ct.tf([-1.0], [1, 3, 3, 1])), 0.3, 60.0)
    m = loop_margins(-ct.tf([1.0], [1, 3, 3, 1]) * ct.tf([kp, ki], [1, 0]) * -1)
    assert m["pm_deg"] == pytest.approx(60.0, abs=1e-6) and m["wgc_rad_s"] == pytest.approx(0.3)


def test_pidtune_meets_its_margins_on_python_control():
    P = ct.tf([-1.0], [1, 3, 3, 1])
    kp, ki, wc = pi_pidtune(_freq(P), 60.0, w_max=10.0, gm_min=2.0)
    m = loop_margins(-P * ct.tf([kp, ki], [1, 0]))
    assert m["pm_deg"] >= 59.5 and m["gm"] >= 2.0 and m["closed_loop_stable"]
    assert m["wgc_rad_s"] == pytest.approx(wc, rel=0.05)
    with pytest.raises(SwseError, match="no crossover"):
        pi_pidtune(_freq(P), 89.0, w_max=10.0, w_min=1.0)


def test_loop_closed_on_its_plant_is_the_whole_closed_loop(tuned):
    """The poles of feedback(L) are the eigenvalues of the full closed loop linearized with the
    tuned gains (one mode less: the PI integrator carried by the plant input)."""
    t = tuned.loops["ipbc_voltage"]
    cl = ct.poles(ct.feedback(t.loop_transfer()))
    full = linearize(tuned.params, t.v_wind, t.mode).poles()
    np.testing.assert_allclose(np.sort_complex(cl), np.sort_complex(full), rtol=1e-6, atol=1e-6)


def test_tune_reports_targets_met_and_separation(tuned):
    cur, vol, pit = (tuned.loops[n] for n in ("ipbc_current", "ipbc_voltage", "pitch"))
    assert cur.wgc_rad_s == pytest.approx(2 * math.pi * 50, rel=1e-6)
    assert vol.wgc_rad_s == pytest.approx(50.0, rel=1e-6) and vol.pm_deg == pytest.approx(90)
    poles = ct.poles(ct.feedback(pit.loop_transfer()))
    zeta = -poles.real / np.abs(poles)
    assert np.min(np.abs(poles - complex(-0.7 * 4, 4 * math.sqrt(1 - 0.49)))) < 1e-6
    assert np.all(zeta[np.abs(poles) < 20] >= 0.69)   # the placed pair dominates the slow modes
    assert all(t.closed_loop_stable for t in tuned.loops.values()) and tuned.ok
    assert set(tuned.separation.inner) == {"ipbc_current", "ipbc_voltage"}
    sched = pit.schedule
    assert list(sched.v_mps) == list(RED["pitch"].schedule_winds)
    assert np.all(np.diff(sched.kp) < 0) and sched.closed_loop_stable.all()
    bode = tuned.plot_bode()
    assert len(bode.axes) == 6


def test_to_toml_round_trip(tuned, tmp_path):
    path = tmp_path / "tuned.toml"
    text = tuned.to_toml(path)
    assert text.splitlines()[1] == 'extends = "paper-1p5mw"'
    assert "x_droop" not in text and text.count("source = \"swse_opt.control.tune: ") >= 4
    p = load_params(path)
    for name in ("pitch_kp", "pitch_ki", "v_kp", "v_ki", "i_kp", "i_ki"):
        assert getattr(p.control, name) == getattr(tuned.params.control, name)
    assert p.control.x_droop == tuned.base.control.x_droop


@pytest.mark.parametrize("target, match", [
    ({"ipbc_current": {"bandwidth_rad_s": 1e5}}, r"ipbc_current.*above.*f_sw.*achievable"),
    ({"ipbc_current": {"bandwidth_rad_s": 100.0}}, r"ipbc_current.*below its outer.*msc_power"),
    ({"ipbc_voltage": {"bandwidth_rad_s": 10.0}}, r"ipbc_voltage.*outer loop pitch.*achievable"),
    ({"ipbc_voltage": {"a": 3.0}}, r"ipbc_voltage.*symmetric optimum"),
    ({"ipbc_voltage": {"crossover_rad_s": 50.0, "pm_deg": 30.0}}, r"there it gives"),
    ({"pitch": {"bogus": 1.0}}, r"unknown target key"),
    ({"nosuch": {"zeta": 0.5}}, r"unknown loop"),
])
def test_bad_targets_name_loop_and_range(target, match):
    with pytest.raises(SwseError, match=match):
        tune("paper-1p5mw", targets=target)


def test_algebraic_loop_break_equals_the_zero_gain_plant(params):
    """Breaking a loop algebraically at the PI output of the model as built (the method of the
    full-fidelity loops) gives the same plant as rebuilding the model with the gains at zero."""
    import dataclasses

    spec = RED["ipbc_voltage"]
    alg = dataclasses.replace(spec, name="ipbc_voltage_alg", error=None, kp=None, ki=None,
                              gains_of=lambda p: (p.control.v_kp, p.control.v_ki))
    w = np.logspace(0, 4, 9)
    np.testing.assert_allclose(loop_plant(params, alg).freqresp(w),
                               loop_plant(params, spec).freqresp(w), rtol=1e-7)


def test_full_loop_closed_on_its_plant_is_the_full_closed_loop(params):
    """The PLL broken algebraically and closed again with the model's own gains has the
    eigenvalues of the whole full-fidelity closed loop (one mode less: the PI integrator)."""
    spec = LOOPS["full"]["pll"]
    pl = loop_plant(params, spec)
    kp, ki = spec.gains(params)
    A, B, C = pl.ss.A, pl.ss.B, pl.ss.C
    Acl = np.block([[A + kp * B @ C, B], [ki * C, np.zeros((1, 1))]])
    full = linearize(params, 9.0, "N", fidelity="full").poles()
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(Acl)),
                               np.sort_complex(full), rtol=1e-6, atol=1e-6)


def test_verify_agrees_and_flags_a_rate_limited_step(tuned):
    rep = verify(tuned.params)
    assert rep.ok and set(rep.table.loop) == set(RED)
    nl = rep.table[rep.table.model == "nonlinear"].set_index("loop")
    lin = rep.table[rep.table.model == "linear"].set_index("loop")
    np.testing.assert_allclose(nl.rise_time_s, lin.rise_time_s, rtol=0.05)
    assert np.all(np.abs(nl.ss_error) < 0.01)
    # a 1 % speed step kicks the pitch past its 10 deg/s rate limit: not linear any more
    big = verify(tuned.params, loops=["pitch"], step_frac=0.01)
    row = big.table[big.table.model == "nonlinear"].iloc[0]
    assert not row.agrees and row.note.startswith("disagrees")
    assert len(rep.plot().axes) == 3


def test_tune_cli(tmp_path, capsys):
    out, plot = tmp_path / "t.toml", tmp_path / "bode.png"
    assert main(["tune", "--out", str(out), "--plot", str(plot),
                 "--target", "pitch.zeta=0.8", "--target", "pitch.omega_n_rad_s=3"]) == 0
    assert load_params(out).control.pitch_kp > 0 and plot.stat().st_size > 0
    assert main(["tune", "--target", "ipbc_current.bandwidth_rad_s=1e5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "achievable range" in err[0]
    assert main(["tune", "--target", "pitch.zeta"]) == 2


def test_pidtune_target_on_the_exact_voltage_plant():
    """PM target alone: the largest crossover below f_sw/10 that keeps PM >= 60 deg and
    GM >= 6 dB, checked with python-control's margins on the loop it returns."""
    res = tune("paper-1p5mw", targets={"ipbc_voltage": {"pm_deg": 60.0}},
               loops=["ipbc_voltage"])
    t = res.loops["ipbc_voltage"]
    assert t.rule == "pidtune" and t.closed_loop_stable
    assert t.pm_deg >= 59.5 and t.gm_db >= 6.0
    assert t.wgc_rad_s > 50.0            # faster than the bandwidth default, same margins floor
