"""Turbine aerodynamics against independent numbers."""

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import minimize

from swse_opt import load_params
from swse_opt.components import turbine as wt
from swse_opt.components.drivetrain import one_mass_model, two_mass_model
from swse_opt.steady import operating_point


def test_cp_max_matlab_found_by_optimisation(params):
    lam, cpm = wt.cp_optimum(params.turbine.cp)
    assert lam == pytest.approx(8.10, abs=0.01)
    assert cpm == pytest.approx(0.480, abs=5e-4)
    # an independent 2-D search over (lambda, beta) finds beta = 0
    r = minimize(lambda z: -float(wt.cp(z[0], abs(z[1]), params.turbine.cp)), [7.0, 2.0],
                 method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-12})
    assert abs(r.x[1]) < 1e-3 and -r.fun == pytest.approx(cpm, rel=1e-6)


def test_cp_max_slootweg():
    p = load_params("paper-1p5mw-slootweg")
    lam, cpm = wt.cp_optimum(p.turbine.cp)
    assert lam == pytest.approx(6.91, abs=0.02) and cpm == pytest.approx(0.4412, abs=5e-4)


def test_mppt_calibration(params):
    """Calibration target, not a result: R and the gear ratio were fitted
    (swse_opt.studies.calibration.calibrate_turbine) to 0.48 pu at 9 m/s, 0.9 pu speed."""
    op = operating_point(params, 9.0)
    assert op.p_mppt_pu == pytest.approx(0.48, abs=1e-3)
    assert op.omega_pu == pytest.approx(0.90, abs=1e-3)
    # eq. (1) at the optimal speed equals the aerodynamic power at lambda_opt
    K = wt.mppt_gain_pu(params)
    w = float(wt.mppt_speed_pu(10.0, params))
    assert K * w ** 3 == pytest.approx(wt.aero_power(w, 10.0, 0.0, params) / 1.5e6, rel=1e-6)


def test_tracking_curve_shape(params):
    t = params.turbine
    w = np.linspace(0.5, 1.3, 801)
    pm = wt.mppt_power_pu(w, params)
    assert np.all(pm[w < t.omega_A] == 0) and np.all(np.diff(pm) >= -1e-12)
    assert pm.max() == pytest.approx(t.P_track_max)


def test_table_interpolant_matches_formula(params):
    tab = wt.cp_table_interpolant(params.turbine.cp, np.linspace(2, 14, 121),
                                  np.linspace(0, 20, 41))
    for lam, b in [(8.1, 0.0), (6.3, 4.2), (11.0, 12.5)]:
        assert float(tab(lam, b)) == pytest.approx(float(wt.cp(lam, b, params.turbine.cp)),
                                                   abs=2e-4)
    comp = wt.turbine_model(params, cp_source="table")
    out = comp.function()(0, [], [9.0, 0.0, 0.9], [])[2]
    assert float(out[0]) == pytest.approx(wt.aero_power(0.9, 9.0, 0.0, params), rel=1e-3)


@pytest.mark.parametrize("factory", [one_mass_model, two_mass_model])
def test_drivetrain_jacobian_and_flat(params, factory):
    c = factory(params.drivetrain, params.base)
    f = c.function()
    x = np.array([1.0] * len(c.x))
    if len(c.x) == 3:   # shaft twist carrying the torque
        x[2] = 5000.0 / params.drivetrain.K_shaft
    u = np.array([5000.0, 5000.0 - params.drivetrain.F_friction * params.base.omega_m])
    ode = np.asarray(f(0, x, u, [])[0]).ravel()
    assert np.max(np.abs(ode)) < 1e-9
    J = ca.Function("J", [c.xs, c.us], [ca.jacobian(c.ode_vec, ca.vertcat(c.xs, c.us))])
    z0 = np.concatenate([x + 0.01, u * 1.1])
    Jn = np.zeros((len(c.x), z0.size))
    for i in range(z0.size):
        h = 1e-6 * max(1.0, abs(z0[i]))
        zp, zm = z0.copy(), z0.copy()
        zp[i] += h
        zm[i] -= h
        nx = len(c.x)
        Jn[:, i] = (np.asarray(f(0, zp[:nx], zp[nx:], [])[0]).ravel()
                    - np.asarray(f(0, zm[:nx], zm[nx:], [])[0]).ravel()) / (2 * h)
    np.testing.assert_allclose(np.asarray(J(z0[:len(c.x)], z0[len(c.x):])), Jn, rtol=1e-5,
                               atol=1e-8)
