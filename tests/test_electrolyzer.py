"""AEL: Faraday constants, Ulleberg U-I and efficiency (both t1 signs), paper rated point, model."""

import dataclasses

import casadi as ca
import numpy as np
import pytest
from jacobian_check import check_jacobian_at

from swse_opt.components import electrolyzer as el
from swse_opt.params import load_params

P = load_params("paper-1p5mw")
EP = P.electrolyzer
UL = EP.ulleberg
UL_PLUS = dataclasses.replace(UL, t1=1.002)
DENSITIES = np.array([0.05, 0.1, 0.2, 0.3, 0.4]) * 1e4  # A/cm^2 -> A/m^2


def model_outputs(ael_params, i_stack, **kw):
    comp = el.ael_model(ael_params, **kw)
    f = comp.output_function(list(comp.y))
    return {k: float(v) for k, v in f(x=ca.DM(0, 1), u=i_stack, z=ca.DM(0, 1)).items()}


def test_charge_and_volume_per_kg():
    i_for_1kg_per_h = 1.0 / (el.h2_rate_kg_s(1.0, 1) * 3600.0)  # A for 1 kg/h with one cell
    assert i_for_1kg_per_h / 1e3 == pytest.approx(26.59, rel=1e-4)  # kAh per kg
    assert 1.0 / el.M_H2 == pytest.approx(496.06, abs=0.01)  # mol/kg
    nm3_per_kg = el.h2_rate_nm3_h(1.0, 1) / (el.h2_rate_kg_s(1.0, 1) * 3600.0)
    assert nm3_per_kg == pytest.approx(11.12, abs=0.005)
    assert el.V_M_NORMAL * 1e3 == pytest.approx(22.414, abs=1e-3)
    # linear in cells, current and efficiency
    assert el.h2_rate_kg_s(4800.0, 160, 0.9) == pytest.approx(
        0.9 * 160 * 4800.0 / (2 * 96485.33212) * 2.01588e-3, rel=1e-12)


@pytest.mark.parametrize(("coeffs", "expected"), [
    (UL, [1.51, 1.60, 1.71, 1.80, 1.89]),
    (UL_PLUS, [1.77, 1.86, 1.97, 2.07, 2.15]),
])
def test_ulleberg_cell_voltage_80C(coeffs, expected):
    u = el.cell_voltage_ulleberg(DENSITIES, 80.0, coeffs)
    np.testing.assert_allclose(u, expected, atol=0.01)
    assert isinstance(el.cell_voltage_ulleberg(1000.0, 80.0, coeffs), float)


def test_ulleberg_temperature_trend_of_chosen_t1():
    u20 = el.cell_voltage_ulleberg(DENSITIES[[0, -1]], 20.0, UL)
    np.testing.assert_allclose(u20, [1.76, 2.19], atol=0.01)  # Ulleberg 2003 (IJHE 28, 21-33) at 20 C
    assert np.all(u20 > el.cell_voltage_ulleberg(DENSITIES[[0, -1]], 80.0, UL))


def test_ulleberg_log_argument_error_names_value():
    bad = dataclasses.replace(UL, t1=-1.002)  # the paper's table value
    with pytest.raises(ValueError, match=r"log argument .* = -428\.03 <= 0 .*t1 = -1\.002"):
        el.cell_voltage_ulleberg(500.0, 80.0, bad)
    with pytest.raises(ValueError, match=r"= -0\.716119 <= 0 at i = 2 A/m\^2"):
        el.cell_voltage_ulleberg([0.5, 1.0, 2.0], 80.0, bad)  # fails at the last element only
    with pytest.raises(ValueError, match="T > 0"):
        el.cell_voltage_ulleberg(500.0, 0.0, UL)
    with pytest.raises(ValueError, match="t1 = -1.002"):
        el.ael_model(dataclasses.replace(EP, model="ulleberg", ulleberg=bad))
    # symbolic input is not checked (no value to check)
    x = ca.SX.sym("i")
    assert isinstance(el.cell_voltage_ulleberg(x, 80.0, bad), ca.SX)


def test_faraday_efficiency_80C():
    j_ma_cm2 = np.array([20.0, 50.0, 100.0, 300.0])
    eta = el.faraday_efficiency(j_ma_cm2 * 10.0, UL)
    np.testing.assert_allclose(eta, [0.60, 0.89, 0.956, 0.977], atol=0.005)
    assert el.faraday_efficiency(0.0, UL) == 0.0


def test_specific_energy():
    for u, kwh in ((1.229, 32.7), (1.481, 39.4), (2.0, 53.2)):
        assert el.specific_energy_kwh_per_kg(u) == pytest.approx(kwh, abs=0.05)
    assert el.specific_energy_kwh_per_kg(1.9, 0.95) == pytest.approx(26.59 * 1.9 / 0.95, rel=1e-4)
    # consistent with the production rate: energy / mass at a stack operating point
    i, u_stack = 4800.0, 311.0
    kwh_per_kg = u_stack * i / 1e3 / (el.h2_rate_kg_s(i, 160) * 3600.0)  # kWh/h / kg/h
    assert kwh_per_kg == pytest.approx(el.specific_energy_kwh_per_kg(u_stack / 160), rel=1e-12)


def test_paper_model_rated_point():
    i = el.stack_current_for_power(EP, EP.P_rated)
    u = el.stack_voltage_paper(i, EP.E_rev, EP.R_int)
    assert i == pytest.approx(4.8e3, rel=0.01)
    assert u == pytest.approx(311.0, abs=1.0)
    assert u * i == pytest.approx(EP.P_rated, rel=1e-12)
    # rated 0.4 A/cm^2: within the range of Ulleberg 2003, Int. J. Hydrogen Energy 28, 21-33
    assert i / EP.A_cell == pytest.approx(4000.0, rel=0.01)
    # closed form vs the textbook root, and the stack SEC about 51.9 kWh/kg
    root = (-EP.E_rev + np.sqrt(EP.E_rev ** 2 + 4 * EP.R_int * EP.P_rated)) / (2 * EP.R_int)
    assert el.current_for_power_paper(EP.P_rated, EP.E_rev, EP.R_int) == pytest.approx(root)
    assert el.specific_energy_kwh_per_kg(u / EP.n_cells) == pytest.approx(51.9, abs=0.5)


def test_ulleberg_current_for_power_roundtrip():
    eu = dataclasses.replace(EP, model="ulleberg")
    p = np.array([0.0, 1.5e5, 7.5e5, 1.5e6])
    i = el.stack_current_for_power(eu, p)
    u = EP.n_cells * el.cell_voltage_ulleberg(i / EP.A_cell, EP.T, UL)
    np.testing.assert_allclose(u * i, p, rtol=1e-10, atol=1e-6)
    assert isinstance(el.stack_current_for_power(eu, 1e6), float)
    with pytest.raises(ValueError, match=">= 0"):
        el.stack_current_for_power(eu, -1.0)


@pytest.mark.parametrize(("coeffs", "E_cell"), [(UL, 1.49), (UL_PLUS, 1.75)])
def test_linearise_ulleberg(coeffs, E_cell):
    E, r = el.linearise_ulleberg(coeffs, 80.0, (600.0, 3000.0))
    assert E == pytest.approx(E_cell, abs=0.01)
    assert r == pytest.approx(1.10e-4, rel=0.02)
    j = np.linspace(600.0, 3000.0, 50)
    assert np.max(np.abs(E + r * j - el.cell_voltage_ulleberg(j, 80.0, coeffs))) < 0.025
    E_s, R_s = el.linearise_ulleberg(coeffs, 80.0, (600.0, 3000.0), EP.n_cells, EP.A_cell)
    assert E_s == pytest.approx(EP.n_cells * E) and R_s == pytest.approx(EP.n_cells * r / EP.A_cell)
    if coeffs is UL:  # the default parameter set's E_rev, R_int come from this fit
        assert E_s == pytest.approx(EP.E_rev, rel=0.02)
        assert R_s == pytest.approx(EP.R_int, rel=0.01)


@pytest.mark.parametrize("model", ["paper", "ulleberg"])
def test_model_outputs_match_helpers(model):
    ep = dataclasses.replace(EP, model=model)
    i = 3000.0
    y = model_outputs(ep, i)
    j = i / EP.A_cell
    u = (el.stack_voltage_paper(i, EP.E_rev, EP.R_int) if model == "paper"
         else EP.n_cells * el.cell_voltage_ulleberg(j, EP.T, UL))
    eta = el.faraday_efficiency(j, UL)
    assert y["u_stack"] == pytest.approx(u, rel=1e-12)
    assert y["p_ael"] == pytest.approx(u * i, rel=1e-12)
    assert y["j_cell"] == pytest.approx(j)
    assert y["eta_F"] == pytest.approx(eta, rel=1e-12)
    assert y["mdot_h2"] == pytest.approx(el.h2_rate_kg_s(i, EP.n_cells, eta), rel=1e-12)
    assert model_outputs(ep, i, faraday=False)["eta_F"] == 1.0
    # negative averaged current stays finite in the Ulleberg model
    assert np.isfinite(model_outputs(ep, -100.0)["u_stack"])
    comp = el.ael_model(ep)
    assert comp.units["mdot_h2"] == "kg/s" and comp.units["u_stack"] == "V"


@pytest.mark.parametrize("model", ["paper", "ulleberg"])
@pytest.mark.parametrize("i_stack", [600.0, 4800.0])
def test_model_jacobian(model, i_stack):
    comp = el.ael_model(dataclasses.replace(EP, model=model))
    check_jacobian_at(comp, {"i_stack": i_stack})
