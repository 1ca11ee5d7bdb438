"""Tests of swse_opt.components.converters: averaged back-to-back converter."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from jacobian_check import check_jacobian

from swse_opt.components.converters import b2b_model, b2b_steady_state
from swse_opt.components.dfig import dfig_steady_state, inv_park
from swse_opt.params import load_params

P = load_params("paper-1p5mw")
C, D, B = P.converter, P.dfig, P.base
W_S = 2 * math.pi * P.grid.f
SLIPS = np.linspace(-0.3, 0.3, 7)


def _eval(comp, xd, ud):
    f = comp.function()
    ode, _, y = f(0.0, [xd[n] for n in comp.x], [ud[n] for n in comp.u], ca.DM(0, 1))
    return (dict(zip(comp.x, np.array(ode).ravel(), strict=True)),
            dict(zip(comp.y, np.array(y).ravel(), strict=True)))


def _operating_point(slip, P_gen=1.2e6, Q_gen=0.1e6, i_gq=0.0):
    ss = dfig_steady_state(D, P.grid.U_rated, P.grid.f, slip, P_gen, Q_gen,
                           convention="generator")
    bs = b2b_steady_state(C, D, ss.u_rq, ss.u_rd, ss.i_rq, ss.i_rd, ss.u_sd, ss.u_sq,
                          ss.omega_s, i_gq=i_gq)
    u = {"u_qr": ss.u_rq, "u_dr": ss.u_rd, "i_qr": ss.i_rq, "i_dr": ss.i_rd,
         "u_cd": bs.u_cd, "u_cq": bs.u_cq, "u_gd": ss.u_sd, "u_gq": ss.u_sq,
         "omega": ss.omega_s}
    return ss, bs, bs.states(), u


@pytest.mark.parametrize("i_gq", [0.0, 300.0, -500.0])
def test_b2b_flat_run_and_energy_balance(i_gq):
    m = b2b_model(C, D)
    for s in SLIPS:
        ss, bs, x, u = _operating_point(s, i_gq=i_gq)
        ode, y = _eval(m, x, u)
        # DC link: C u_dc du_dc/dt in pu of the system power base; inductor: L di/dt in pu volts
        assert abs(C.C_dc * x["u_dc"] * ode["u_dc"] / B.P) < 1e-9, (s, ode)
        assert abs(C.L_g * ode["i_gd"] / B.U_peak_ph) < 1e-9
        assert abs(C.L_g * ode["i_gq"] / B.U_peak_ph) < 1e-9
        # the rotor power the DFIG delivers is what enters the MSC
        assert y["P_msc"] == pytest.approx(ss.P_r_gen, abs=1e-9 * B.P)
        # energy balance: in = out + losses, every loss positive
        assert y["P_msc"] == pytest.approx(y["P_g"] + y["P_loss"], abs=1e-9 * B.P)
        assert y["P_loss"] == pytest.approx(
            y["P_loss_msc"] + y["P_loss_lsc"] + y["P_loss_Rg"], rel=1e-12)
        assert min(y["P_loss_msc"], y["P_loss_lsc"], y["P_loss_Rg"]) > 0
        assert y["Q_g"] == pytest.approx(-1.5 * x["i_gq"] * u["u_gd"], abs=1e-9 * B.P)
        # steady-state dataclass agrees with the model outputs
        for n in ("P_msc", "P_lsc", "P_loss_msc", "P_loss_lsc", "P_loss_Rg", "P_g"):
            assert getattr(bs, n) == pytest.approx(y[n], abs=1e-9 * B.P), n


def test_b2b_flat_run_fails_when_unbalanced():
    """A 1 kW mismatch on the LSC side shows up as du_dc/dt = -1 kW / (C u_dc)."""
    m = b2b_model(C, D)
    _, _, x, u = _operating_point(0.2)
    i_extra = 1e3 / (1.5 * u["u_cd"])
    x["i_gd"] += i_extra
    ode, y = _eval(m, x, u)
    dP = 1.5 * (u["u_cd"] * i_extra) + 1.5 * C.R_on * (
        (x["i_gd"]) ** 2 - (x["i_gd"] - i_extra) ** 2)
    assert C.C_dc * x["u_dc"] * ode["u_dc"] == pytest.approx(-dP, rel=1e-9)


def test_b2b_energy_balance_off_equilibrium():
    """d/dt (E_dc + E_L) = P_msc - P_g - P_loss at an arbitrary (non-steady) point."""
    m = b2b_model(C, D)
    rng = np.random.default_rng(5)
    for _ in range(5):
        x = {"u_dc": 1100 + 100 * rng.random(), "i_gd": 800 * rng.normal(),
             "i_gq": 800 * rng.normal()}
        u = {n: 300 * rng.normal() for n in ("u_qr", "u_dr", "u_cd", "u_cq", "u_gd", "u_gq")}
        u.update(i_qr=1500 * rng.normal(), i_dr=1500 * rng.normal(), omega=W_S)
        ode, y = _eval(m, x, u)
        dE_dc = C.C_dc * x["u_dc"] * ode["u_dc"]
        dE_L = 1.5 * C.L_g * (x["i_gd"] * ode["i_gd"] + x["i_gq"] * ode["i_gq"])
        assert dE_dc + dE_L == pytest.approx(y["P_msc"] - y["P_g"] - y["P_loss"],
                                             abs=1e-9 * B.P)
        assert y["E_dc"] == pytest.approx(0.5 * C.C_dc * x["u_dc"] ** 2, rel=1e-12)


def test_conduction_loss_is_sum_over_phases_of_actual_currents():
    m = b2b_model(C, D)
    x = {"u_dc": 1150.0, "i_gd": 420.0, "i_gq": -130.0}
    u = {"u_qr": 50.0, "u_dr": -20.0, "i_qr": -900.0, "i_dr": 1300.0, "u_cd": 470.0,
         "u_cq": 10.0, "u_gd": 469.0, "u_gq": 0.0, "omega": W_S}
    _, y = _eval(m, x, u)
    th = np.linspace(0.0, 2 * np.pi, 9)
    # actual rotor current = turns_ratio * stator-referred current
    i_r = np.vstack(inv_park(D.turns_ratio * u["i_dr"], D.turns_ratio * u["i_qr"], th))
    i_g = np.vstack(inv_park(x["i_gd"], x["i_gq"], th))
    np.testing.assert_allclose(C.R_on * (i_r ** 2).sum(axis=0), y["P_loss_msc"], rtol=1e-12)
    np.testing.assert_allclose(C.R_on * (i_g ** 2).sum(axis=0), y["P_loss_lsc"], rtol=1e-12)
    np.testing.assert_allclose(C.R_g * (i_g ** 2).sum(axis=0), y["P_loss_Rg"], rtol=1e-12)
    # modulation indices: 2 |u| / u_dc, MSC on the actual rotor voltage
    assert y["m_lsc"] == pytest.approx(2 * math.hypot(470.0, 10.0) / 1150.0, rel=1e-12)
    assert y["m_msc"] == pytest.approx(
        2 * math.hypot(50.0, -20.0) / D.turns_ratio / 1150.0, rel=1e-12)


def test_b2b_steady_state_without_solution():
    with pytest.raises(ValueError, match="no balanced LSC current"):
        # the rotor draws 15 MW that a 1 V bus cannot supply through R_on + R_g
        b2b_steady_state(C, D, 0.0, 100.0, 0.0, 1e5, 1.0, 0.0, W_S)


def test_b2b_jacobians_match_finite_differences():
    m = b2b_model(C, D)
    _, _, xd, ud = _operating_point(-0.2, i_gq=200.0)
    rng = np.random.default_rng(7)
    x0 = np.array([xd[n] * (1 + 0.1 * rng.normal()) + 10 * rng.normal() for n in m.x])
    u0 = np.array([ud[n] * (1 + 0.1 * rng.normal()) + 10 * rng.normal() for n in m.u])
    check_jacobian(m, x0, u0, rtol=1e-6, outputs=False)
