"""Averaged 16-IPBC: flat run, static relation, per-group vs lumped, ripple, Jacobians."""

import dataclasses

import casadi as ca
import numpy as np
import pytest
from jacobian_check import check_jacobian_at

from swse_opt.components import buck as bk
from swse_opt.components.electrolyzer import ael_model, current_for_power_paper
from swse_opt.components.rectifier import dc_per_ac, rectifier_model
from swse_opt.params import load_params

P = load_params("paper-1p5mw")
BP, EP = P.buck, P.electrolyzer


def evaluate(comp, point):
    """(ode dict, y dict) of a component at named values."""
    f = comp.function()
    res = f(t=0, x=[point[n] for n in comp.x], u=[point[n] for n in comp.u], z=ca.DM(0, 1))
    ode = dict(zip(comp.x, np.array(res["ode"]).ravel(), strict=True))
    y = dict(zip(comp.y, np.array(res["y"]).ravel(), strict=True))
    return ode, y


def rated_point():
    """Consistent steady state: u_dc2 at the rated AC voltage, rated paper-model AEL current."""
    u_dc2 = dc_per_ac("current-source") * P.grid.U_rated
    i_stack = float(current_for_power_paper(EP.P_rated, EP.E_rev, EP.R_int))
    u_stack = EP.E_rev + EP.R_int * i_stack
    n = BP.phases_per_group
    i_g = i_stack / BP.groups
    d = (u_stack + BP.R_L / n * i_g) / u_dc2
    pt = {"u_dc2": u_dc2, "u_stack": u_stack, "i_rect": d * i_stack, "d": d}
    pt |= {f"i_L{g + 1}": i_g for g in range(BP.groups)}
    pt |= {f"d_{g + 1}": d for g in range(BP.groups)}
    return pt


def test_static_relations():
    assert bk.output_voltage(0.44, 704.0) == pytest.approx(309.76)
    assert bk.input_current(0.44, 4800.0) == pytest.approx(2112.0)
    d, u_in, i_out = 0.37, 650.0, 3000.0
    assert bk.output_voltage(d, u_in) * i_out == pytest.approx(u_in * bk.input_current(d, i_out))
    # lossless averaged model in steady state reproduces eq. (5)
    comp = bk.ipbc_model(dataclasses.replace(BP, R_L=0.0), common_duty=True)
    pt = {"u_dc2": u_in, "d": d, "i_rect": d * i_out, "u_stack": bk.output_voltage(d, u_in)}
    pt |= {f"i_L{g + 1}": i_out / 4 for g in range(4)}
    ode, y = evaluate(comp, pt)
    assert max(abs(v) for v in ode.values()) < 1e-9
    assert y["p_in"] == pytest.approx(y["p_out"], rel=1e-12)


def test_flat_run_derivatives_per_unit():
    base = P.base
    i_base = base.P / base.U_dc2
    pt = rated_point()
    assert BP.d_min < pt["d"] < BP.d_max
    # d = U_stack / U_dc2 (Erickson & Maksimovic, Fundamentals of Power Electronics, ch. 2),
    # U_dc2 = sqrt(3/2) U_LL of the current-source-fed rectifier
    assert pt["d"] == pytest.approx(0.44, abs=0.01)
    for kw in ({}, {"common_duty": True}):
        ode, y = evaluate(bk.ipbc_model(BP, **kw), pt)
        assert abs(ode["u_dc2"]) / base.U_dc2 < 1e-9
        assert max(abs(ode[f"i_L{g + 1}"]) for g in range(4)) / i_base < 1e-9
        assert y["i_stack"] == pytest.approx(4826.4, rel=1e-4)


def _chain():
    """Rectifier (power drive) + IPBC + paper AEL, composed by signal name."""
    rect = rectifier_model(P.rectifier, drive="power")
    ipbc = bk.ipbc_model(BP, common_duty=True)
    ael = ael_model(EP)
    u_stack = ca.substitute(ael.y["u_stack"], ael.sym["i_stack"], ipbc.y["i_stack"])
    i_rect = ca.substitute(rect.y["i_rect"], rect.sym["u_dc2"], ipbc.sym["u_dc2"])
    rhs = ca.substitute(ipbc.ode_vec, ca.vertcat(ipbc.sym["u_stack"], ipbc.sym["i_rect"]),
                        ca.vertcat(u_stack, i_rect))
    u = ca.vertcat(ipbc.sym["d"], rect.sym["p_ac"])
    return ipbc, ca.Function("rhs", [ipbc.xs, u], [rhs])


def test_flat_run_of_rectifier_buck_ael_chain():
    ipbc, rhs = _chain()
    pt = rated_point()
    x0 = np.array([pt[n] for n in ipbc.x])
    p_ac = pt["u_dc2"] * pt["i_rect"]
    u0 = np.array([pt["d"], p_ac])
    assert np.max(np.abs(np.array(rhs(x0, u0))) / np.r_[P.base.U_dc2, [1e3] * 4]) < 1e-9
    xs, us = ca.SX.sym("x", x0.size), ca.SX.sym("u", 2)
    sim = ca.integrator("sim", "cvodes", {"x": xs, "p": us, "ode": rhs(xs, us)}, 0.0, 0.2,
                        {"abstol": 1e-10, "reltol": 1e-12})
    xf = np.array(sim(x0=x0, p=u0)["xf"]).ravel()
    np.testing.assert_allclose(xf, x0, rtol=1e-9)
    # and a 1 % power step moves it (the test can fail)
    xf2 = np.array(sim(x0=x0, p=u0 * [1.0, 1.01])["xf"]).ravel()
    assert abs(xf2[0] - x0[0]) > 0.1


def test_per_group_with_equal_duties_matches_lumped():
    rng = np.random.default_rng(1)
    grp = bk.ipbc_model(BP, per_group=True)
    com = bk.ipbc_model(BP, per_group=True, common_duty=True)
    lum = bk.ipbc_model(BP, per_group=False)
    L_N = BP.L_phase / (BP.groups * BP.phases_per_group)
    for _ in range(5):
        d, u_in = rng.uniform(0.1, 0.9), rng.uniform(600, 750)
        u_o, i_rect = rng.uniform(250, 320), rng.uniform(0, 3000)
        split = rng.uniform(500, 1500, BP.groups)  # unequal group currents
        pt = {"u_dc2": u_in, "u_stack": u_o, "i_rect": i_rect, "d": d, "i_L": split.sum()}
        pt |= {f"i_L{g + 1}": split[g] for g in range(4)} | {f"d_{g + 1}": d for g in range(4)}
        o_g, y_g = evaluate(grp, pt)
        o_c, _ = evaluate(com, pt)
        o_l, y_l = evaluate(lum, pt)
        assert o_g == pytest.approx(o_c, rel=1e-12)
        assert sum(o_g[f"i_L{g + 1}"] for g in range(4)) == pytest.approx(o_l["i_L"], rel=1e-10)
        assert o_g["u_dc2"] == pytest.approx(o_l["u_dc2"], rel=1e-10, abs=1e-9)
        # the lumped L/N equation written out
        i = split.sum()
        assert L_N * o_l["i_L"] == pytest.approx(d * u_in - u_o - BP.R_L / 16 * i, rel=1e-10)
        assert y_g["i_stack"] == pytest.approx(y_l["i_stack"])


def test_power_identity():
    rng = np.random.default_rng(2)
    comp = bk.ipbc_model(BP)
    n = BP.phases_per_group
    pt = {"u_dc2": 700.0, "u_stack": 300.0, "i_rect": 1000.0}
    pt |= {f"i_L{g + 1}": rng.uniform(800, 1400) for g in range(4)}
    pt |= {f"d_{g + 1}": rng.uniform(0.3, 0.6) for g in range(4)}
    ode, y = evaluate(comp, pt)
    stored = sum(BP.L_phase / n * pt[f"i_L{g}"] * ode[f"i_L{g}"] for g in range(1, 5))
    lost = sum(BP.R_L / n * pt[f"i_L{g}"] ** 2 for g in range(1, 5))
    assert y["p_in"] - y["p_out"] == pytest.approx(stored + lost, rel=1e-9)


def test_clip_duty_hard_and_smooth():
    d = np.linspace(-0.5, 1.5, 401)
    hard = bk.clip_duty(d, 0.05, 0.95)
    np.testing.assert_array_equal(hard, np.clip(d, 0.05, 0.95))
    eps = 0.01
    soft = bk.clip_duty(d, 0.05, 0.95, smooth=eps)
    assert np.all(np.diff(soft) > 0) and np.all((soft > 0.05) & (soft < 0.95))
    assert np.max(np.abs(soft - hard)) <= eps / 2 + 1e-12
    x = ca.SX.sym("x")
    f_h = ca.Function("h", [x], [bk.clip_duty(x, 0.05, 0.95)])
    f_s = ca.Function("s", [x], [bk.clip_duty(x, 0.05, 0.95, smooth=eps)])
    np.testing.assert_allclose(np.array(f_h(d.reshape(1, -1))).ravel(), hard)
    np.testing.assert_allclose(np.array(f_s(d.reshape(1, -1))).ravel(), soft, rtol=1e-14)
    with pytest.raises(ValueError, match="d_min"):
        bk.clip_duty(0.5, 0.9, 0.1)
    # the model applies the limit
    pt = rated_point() | {"d": 1.3}
    ode_hi, _ = evaluate(bk.ipbc_model(BP, common_duty=True), pt)
    ode_max, _ = evaluate(bk.ipbc_model(BP, common_duty=True), pt | {"d": BP.d_max})
    assert ode_hi == pytest.approx(ode_max)


def test_phase_ripple_formula_and_switched_waveform():
    u_in, d, L, f_sw = 704.0, 0.44, BP.L_phase, BP.f_sw
    u_o = d * u_in
    # piecewise-linear switched phase current over one period (R = 0, steady state)
    t = np.linspace(0.0, 1.0 / f_sw, 100001)
    on = t < d / f_sw
    slope = np.where(on, (u_in - u_o) / L, -u_o / L)
    i = 300.0 + np.concatenate([[0.0], np.cumsum(slope[:-1] * np.diff(t))])
    assert i[-1] == pytest.approx(i[0], abs=1e-6)  # periodic: volt-second balance
    assert i.max() - i.min() == pytest.approx(bk.phase_ripple(u_o, d, L, f_sw), rel=1e-4)
    # parameter-set claim: about 12 % p-p at the rated point, 300 A per phase
    pt = rated_point()
    ripple = bk.phase_ripple(pt["u_stack"], pt["d"], L, f_sw)
    assert ripple / (pt["i_L1"] / BP.phases_per_group) == pytest.approx(0.12, abs=0.01)


@pytest.mark.parametrize("kw", [{}, {"common_duty": True}, {"per_group": False},
                                {"load": (EP.E_rev, EP.R_int)}, {"smooth_duty": 0.01}])
def test_jacobian(kw):
    comp = bk.ipbc_model(BP, **kw)
    pt = {"u_dc2": 690.0, "u_stack": 305.0, "i_rect": 2000.0, "d": 0.45, "i_L": 4700.0}
    pt |= {f"i_L{g + 1}": 1100.0 + 50 * g for g in range(4)}
    pt |= {f"d_{g + 1}": 0.42 + 0.01 * g for g in range(4)}
    check_jacobian_at(comp, pt)
    assert set(comp.units) >= {*comp.x, *comp.u, *comp.y}
