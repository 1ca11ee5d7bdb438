"""Tests of swse_opt.components.dfig: Park transform, dq model, SVO relations, steady state."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from jacobian_check import check_jacobian

from swse_opt.components.dfig import (
    dfig_model,
    dfig_steady_state,
    i_rd_for_power,
    i_rq_for_reactive,
    inv_park,
    park,
    svo_relations,
    svo_stator_power,
)
from swse_opt.params import load_params

P = load_params("paper-1p5mw")
D = P.dfig
B = P.base
F_FRIC = P.drivetrain.F_friction
J_TOT = P.drivetrain.J_turbine + P.drivetrain.J_gen
W_S = 2 * math.pi * P.grid.f
U_LL = P.grid.U_rated
SLIPS = np.linspace(-0.3, 0.3, 13)
# (P_s, Q_s) delivered by the stator (generator convention), W / var
PQ_GEN = [(1.2e6, 0.0), (0.5e6, 0.3e6), (1.5e6, -0.4e6)]


def _eval(comp, xd, ud):
    """Numeric ode and outputs of a component at dicts of state/input values."""
    f = comp.function()
    x = [xd[n] for n in comp.x]
    u = [ud[n] for n in comp.u]
    ode, _, y = f(0.0, x, u, ca.DM(0, 1))
    ode = np.array(ode).ravel()
    y = dict(zip(comp.y, np.array(y).ravel(), strict=True))
    return dict(zip(comp.x, ode, strict=True)), y


def _ode_pu(ode):
    """Flux derivatives in pu voltage, speed derivative in pu torque (J domega/dt / T_base)."""
    out = {n: ode[n] / B.U_peak_ph for n in ("psi_qs", "psi_ds", "psi_qr", "psi_dr")}
    out["omega_m"] = ode["omega_m"] * J_TOT / B.T
    return out


# ----------------------------------------------------------------------------- Park

def test_park_q_axis_on_phase_a_at_zero():
    d, q = park(1.0, -0.5, -0.5, 0.0)
    assert d == pytest.approx(0.0, abs=1e-15) and q == pytest.approx(1.0, rel=1e-15)
    a, b, c = inv_park(0.0, 1.0, 0.0)
    np.testing.assert_allclose([a, b, c], [1.0, -0.5, -0.5], atol=1e-15)


def test_park_round_trip_numpy_and_casadi():
    rng = np.random.default_rng(1)
    abc = rng.normal(size=(3, 50))
    abc -= abc.mean(axis=0)  # zero-sequence free
    theta = rng.uniform(-10, 10, size=50)
    d, q = park(*abc, theta)
    np.testing.assert_allclose(np.vstack(inv_park(d, q, theta)), abc, atol=1e-13)
    # zero sequence is discarded by park and restored by inv_park(zero=)
    d0, q0 = park(*(abc + 0.7), theta)
    np.testing.assert_allclose([d0, q0], [d, q], atol=1e-13)
    np.testing.assert_allclose(np.vstack(inv_park(d, q, theta, zero=0.7)), abc + 0.7, atol=1e-13)
    # symbolic version gives the same numbers
    s = ca.SX.sym("s", 4)
    fs = ca.Function("p", [s], list(park(s[0], s[1], s[2], s[3])))
    for k in range(5):
        dk, qk = fs([*abc[:, k], theta[k]])
        assert float(dk) == pytest.approx(d[k], abs=1e-13)
        assert float(qk) == pytest.approx(q[k], abs=1e-13)


def test_balanced_sine_set_is_constant_dq():
    X, phi = 325.0, 0.4
    t = np.linspace(0.0, 0.04, 201)
    th = W_S * t
    abc = [X * np.sin(th + phi - k * 2 * np.pi / 3) for k in (0, 1, 2)]
    d, q = park(*abc, th)
    # x_a = X sin(th + phi)  ->  d = X cos(phi), q = X sin(phi)  (q on phase a, d 90 deg behind)
    np.testing.assert_allclose(d, X * np.cos(phi), rtol=1e-12)
    np.testing.assert_allclose(q, X * np.sin(phi), rtol=1e-12)
    # SVO with this Park: u_a = U sin(theta) -> u_sd = U, u_sq = 0
    d, q = park(*[X * np.sin(th - k * 2 * np.pi / 3) for k in (0, 1, 2)], th)
    np.testing.assert_allclose(d, X, rtol=1e-12)
    np.testing.assert_allclose(q, 0.0, atol=1e-10)


def test_power_invariance_and_reactive_sign():
    rng = np.random.default_rng(2)
    u = rng.normal(size=(3, 40)) * 400
    i = rng.normal(size=(3, 40)) * 900
    u -= u.mean(axis=0)
    i -= i.mean(axis=0)
    th = rng.uniform(0, 2 * np.pi, size=40)
    ud, uq = park(*u, th)
    id_, iq = park(*i, th)
    np.testing.assert_allclose(1.5 * (ud * id_ + uq * iq), (u * i).sum(axis=0), rtol=1e-12)
    # reactive power: a current lagging the voltage by phi gives Q = 3 U_rms I_rms sin(phi) > 0
    U, I, phi = 469.5, 1000.0, 0.6
    t = np.linspace(0, 0.02, 7)
    th = W_S * t
    ua = [U * np.sin(th - k * 2 * np.pi / 3) for k in (0, 1, 2)]
    ia = [I * np.sin(th - phi - k * 2 * np.pi / 3) for k in (0, 1, 2)]
    ud, uq = park(*ua, th)
    id_, iq = park(*ia, th)
    q_dq = 1.5 * (uq * id_ - ud * iq)
    np.testing.assert_allclose(q_dq, 1.5 * U * I * np.sin(phi), rtol=1e-12)


# ----------------------------------------------------------------------------- steady state

@pytest.mark.parametrize("P_gen,Q_gen", PQ_GEN)
def test_steady_state_power_balance_over_slip(P_gen, Q_gen):
    eps = 1e-9 * D.P_n  # rounding allowance
    for s in SLIPS:
        ss = dfig_steady_state(D, U_LL, P.grid.f, s, P_gen, Q_gen, convention="generator")
        assert ss.P_s_gen == pytest.approx(P_gen, rel=1e-12)
        assert ss.Q_s_gen == pytest.approx(Q_gen, abs=1e-9 * D.P_n)
        assert ss.omega_m == pytest.approx((1 - s) * W_S / D.pole_pairs, rel=1e-12)
        assert ss.P_cu_s > 0 and ss.P_cu_r > 0
        # exact balance: electrical in = mechanical out + copper losses
        assert ss.P_s + ss.P_r == pytest.approx(ss.P_mech + ss.P_cu_s + ss.P_cu_r, abs=eps)
        # lossless relations hold within the modelled copper losses:
        # P_mech - (1-s) P_s = -(1-s) P_cu_s,  P_r + s P_s = P_cu_r + s P_cu_s
        dev_mech = ss.P_mech - (1 - s) * ss.P_s
        dev_rot = ss.P_r + s * ss.P_s
        assert abs(dev_mech) <= (1 - s) * ss.P_cu_s + eps
        assert abs(dev_rot) <= ss.P_cu_r + abs(s) * ss.P_cu_s + eps
        assert dev_mech == pytest.approx(-(1 - s) * ss.P_cu_s, abs=eps)
        assert dev_rot == pytest.approx(ss.P_cu_r + s * ss.P_cu_s, abs=eps)
        # referral to the actual rotor side
        assert ss.U_r_actual * D.turns_ratio == pytest.approx(ss.U_r, rel=1e-12)
        assert ss.I_r_actual == pytest.approx(ss.I_r * D.turns_ratio, rel=1e-12)


def test_steady_state_rejects_bad_input():
    with pytest.raises(ValueError):
        dfig_steady_state(D, 0.0, 50.0, 0.1, 1e6, 0.0)
    with pytest.raises(ValueError):
        dfig_steady_state(D, 575.0, 50.0, 0.1, 1e6, 0.0, convention="load")


@pytest.mark.parametrize("P_gen,Q_gen", PQ_GEN)
def test_flat_run_of_dfig_model(P_gen, Q_gen):
    m = dfig_model(D, drivetrain=P.drivetrain)
    for s in SLIPS:
        ss = dfig_steady_state(D, U_LL, P.grid.f, s, P_gen, Q_gen, F=F_FRIC,
                               convention="generator")
        ode, y = _eval(m, ss.states(), ss.inputs())
        assert max(abs(v) for v in _ode_pu(ode).values()) < 1e-9, (s, ode)
        for name, ref in [("P_s", ss.P_s), ("Q_s", ss.Q_s), ("P_r", ss.P_r),
                          ("Q_r", ss.Q_r), ("P_mech", ss.P_mech),
                          ("P_cu", ss.P_cu_s + ss.P_cu_r)]:
            assert y[name] == pytest.approx(ref, abs=1e-9 * D.P_n), name
        assert y["T_e"] == pytest.approx(ss.T_e, abs=1e-9 * B.T)
        assert y["i_dr"] == pytest.approx(ss.i_rd, abs=1e-9 * B.I_peak)
        assert y["P_s_gen"] == pytest.approx(P_gen, rel=1e-9)


def test_flat_run_detects_wrong_torque():
    """The speed derivative responds to a torque error: T_m off by 1 % of T_e is not flat."""
    m = dfig_model(D, drivetrain=P.drivetrain)
    ss = dfig_steady_state(D, U_LL, P.grid.f, 0.1, 1.2e6, 0.0, F=F_FRIC, convention="generator")
    u = ss.inputs()
    u["T_m"] *= 1.01
    ode, _ = _eval(m, ss.states(), u)
    assert ode["omega_m"] == pytest.approx(0.01 * ss.T_m / J_TOT, rel=1e-9)


@pytest.mark.parametrize("frame", ["stationary", "rotor"])
def test_other_frames_match_rotated_steady_state(frame):
    """Synchronous steady state seen from another frame: d/dt of the rotated fluxes (by
    central differences in time, through abc with the Park functions) equals that frame's ode."""
    m = dfig_model(D, frame=frame, J=J_TOT, F=F_FRIC)
    ss = dfig_steady_state(D, U_LL, P.grid.f, 0.2, 1.0e6, 0.2e6, F=F_FRIC,
                           convention="generator")
    w_f = 0.0 if frame == "stationary" else ss.omega_r
    x_sync, u_sync = ss.states(), ss.inputs()

    def rotated(t, vals, pairs):
        out = dict(vals)
        for dn, qn in pairs:
            abc = inv_park(vals[dn], vals[qn], W_S * t)
            out[dn], out[qn] = park(*abc, w_f * t)
        return out

    xp = [("psi_ds", "psi_qs"), ("psi_dr", "psi_qr")]
    up = [("u_ds", "u_qs"), ("u_dr", "u_qr")]
    t0, h = 1.234e-3, 1e-7
    xt = rotated(t0, x_sync, xp)
    ut = {k: v for k, v in rotated(t0, u_sync, up).items() if k in m.u}
    ode, _ = _eval(m, xt, ut)
    xa, xb = rotated(t0 + h, x_sync, xp), rotated(t0 - h, x_sync, xp)
    for n in ("psi_qs", "psi_ds", "psi_qr", "psi_dr"):
        fd = (xa[n] - xb[n]) / (2 * h)
        assert ode[n] == pytest.approx(fd, abs=1e-6 * B.U_peak_ph), n
    assert abs(ode["omega_m"]) * J_TOT / B.T < 1e-9


# ----------------------------------------------------------------------------- SVO

@pytest.mark.parametrize("P_gen,Q_gen", PQ_GEN)
def test_svo_relations_against_full_steady_state(P_gen, Q_gen):
    L_s = D.L_ls + D.L_m
    for s in SLIPS:
        ss = dfig_steady_state(D, U_LL, P.grid.f, s, P_gen, Q_gen, convention="generator")
        i_rd = i_rd_for_power(ss.P_s, ss.u_sd, D)
        i_rq = i_rq_for_reactive(ss.Q_s, ss.u_sd, W_S, D)
        # neglecting R_s: i_r,svo - i_r = (R_s/(w L_m)) * (i_sq, -i_sd) exactly, so the
        # deviation is R_s |i_s| / (w L_m) (~0.8 % of |i_s| for this machine)
        k = D.R_s / (W_S * D.L_m)
        assert i_rd - ss.i_rd == pytest.approx(k * ss.i_sq, abs=1e-9 * B.I_peak)
        assert i_rq - ss.i_rq == pytest.approx(-k * ss.i_sd, abs=1e-9 * B.I_peak)
        assert math.hypot(i_rd - ss.i_rd, i_rq - ss.i_rq) <= k * ss.I_s * (1 + 1e-9)
        assert k < 0.01
        # the SVO stator flux approximations
        assert abs(ss.psi_sd) <= k * L_s * ss.I_s * (1 + 1e-9)
        # inverse relation and gains
        P_back, Q_back = svo_stator_power(i_rd, i_rq, ss.u_sd, W_S, D)
        assert P_back == pytest.approx(ss.P_s, rel=1e-12)
        assert Q_back == pytest.approx(ss.Q_s, abs=1e-9 * D.P_n)
        g = svo_relations(D, ss.u_sd, W_S)
        assert g.K_P * i_rd == pytest.approx(ss.P_s, rel=1e-12)
        assert g.Q_mag + g.K_Q * i_rq == pytest.approx(ss.Q_s, abs=1e-9 * D.P_n)


def test_svo_gain_value():
    # stator-voltage orientation: P_s = 1.5 u_sd i_sd with i_sd = -(L_m/L_s) i_rd, so
    # K_P = 1.5 u_sd L_m / L_s
    u_sd = math.sqrt(2 / 3) * U_LL
    g = svo_relations(D, u_sd, W_S)
    assert -g.K_P == pytest.approx(1.5 * u_sd * D.L_m / (D.L_ls + D.L_m), rel=1e-12)
    # symbolic use
    p = ca.SX.sym("p")
    f = ca.Function("f", [p], [i_rd_for_power(p, u_sd, D)])
    assert float(f(1e6)) == pytest.approx(i_rd_for_power(1e6, u_sd, D), rel=1e-14)


# ----------------------------------------------------------------------------- Jacobians

@pytest.mark.parametrize("frame", ["synchronous", "stationary", "rotor"])
def test_dfig_jacobians_match_finite_differences(frame):
    m = dfig_model(D, frame=frame, J=J_TOT, F=F_FRIC)
    ss = dfig_steady_state(D, U_LL, P.grid.f, 0.15, 1.1e6, 0.2e6, F=F_FRIC,
                           convention="generator")
    rng = np.random.default_rng(3)
    xd, ud = ss.states(), ss.inputs()
    x0 = [xd[n] * (1 + 0.1 * rng.normal()) + 0.05 * rng.normal() for n in m.x]
    u0 = [ud[n] * (1 + 0.1 * rng.normal()) + 20.0 * rng.normal() for n in m.u]
    jac = check_jacobian(m, x0, u0, rtol=1e-6, outputs=False)
    assert np.count_nonzero(jac[:, :len(m.x)]) > len(m.x)   # more than the diagonal populated


def test_dfig_model_argument_errors():
    with pytest.raises(ValueError, match="frame"):
        dfig_model(D, frame="dq", J=1.0)
    with pytest.raises(ValueError, match="inertia"):
        dfig_model(D)
    m = dfig_model(D, drivetrain=P.drivetrain)
    assert m.x == ("psi_qs", "psi_ds", "psi_qr", "psi_dr", "omega_m")
    assert m.u == ("u_qs", "u_ds", "u_qr", "u_dr", "T_m", "omega")
    assert m.units["omega_m"] == "rad/s" and m.units["P_s"] == "W" and m.units["Q_s"] == "var"
    assert "omega" not in dfig_model(D, frame="stationary", J=1.0).u
