"""Every symbolic component: CasADi Jacobians of (ode, y) against central finite differences."""

import casadi as ca
import numpy as np
import pytest

from swse_opt.components.buck import ipbc_model
from swse_opt.components.drivetrain import one_mass_model, two_mass_model
from swse_opt.components.electrolyzer import ael_model
from swse_opt.components.rectifier import rectifier_model
from swse_opt.components.turbine import pitch_actuator_model, turbine_model
from swse_opt.simulation import build_closed_loop, initial_state
from swse_opt.simulation.closed_loop import control_model
from swse_opt.simulation.run import _inputs_vector


def _point(comp, params):
    """A generic interior point: nominal-looking values per signal unit."""
    guess = {"V": 700.0, "A": 1200.0, "W": 5e5, "pu": 0.95, "deg": 3.0, "m/s": 10.0,
             "N*m": 8000.0, "-": 0.4, "rad": 0.3, "kg": 0.1, "pu*s": 1.0, "kg/s": 1e-3}
    x = np.array([guess.get(comp.units[n], 1.0) for n in comp.x])
    u = np.array([guess.get(comp.units[n], 1.0) for n in comp.u])
    return x * (1 + 0.01 * np.arange(x.size)), u * (1 + 0.013 * np.arange(u.size))


def _check(comp, x, u):
    z = ca.vertcat(comp.xs, comp.us)
    expr = ca.vertcat(comp.ode_vec, comp.y_vec)
    f = ca.Function("f", [z], [expr])
    J = np.asarray(ca.Function("J", [z], [ca.jacobian(expr, z)])(np.concatenate([x, u])))
    z0 = np.concatenate([x, u])
    for i in range(z0.size):
        h = 1e-6 * max(1.0, abs(z0[i]))
        zp, zm = z0.copy(), z0.copy()
        zp[i] += h
        zm[i] -= h
        col = (np.asarray(f(zp)).ravel() - np.asarray(f(zm)).ravel()) / (2 * h)
        np.testing.assert_allclose(J[:, i], col, rtol=2e-5,
                                   atol=1e-7 * (1 + np.max(np.abs(col))),
                                   err_msg=f"{comp.name}: d/d{(comp.x + comp.u)[i]}")


@pytest.mark.parametrize("name", ["turbine", "turbine-table", "pitch", "one-mass", "two-mass",
                                  "ipbc", "ael-paper", "ael-ulleberg", "rectifier", "control"])
def test_jacobian(params, name):
    p = params
    comp = {
        "turbine": lambda: turbine_model(p),
        "turbine-table": lambda: turbine_model(p, cp_source="table"),
        "pitch": lambda: pitch_actuator_model(p.turbine),
        "one-mass": lambda: one_mass_model(p.drivetrain, p.base),
        "two-mass": lambda: two_mass_model(p.drivetrain, p.base),
        "ipbc": lambda: ipbc_model(p.buck, per_group=True, common_duty=True),
        "ael-paper": lambda: ael_model(p.electrolyzer),
        "ael-ulleberg": lambda: ael_model(p.replace(electrolyzer__model="ulleberg").electrolyzer),
        "rectifier": lambda: rectifier_model(p.rectifier),
        "control": lambda: control_model(p),
    }[name]()
    x, u = _point(comp, p)
    _check(comp, x, u)


def test_pitch_actuator_limits(params):
    t = params.turbine
    f = pitch_actuator_model(t).function()
    rate = float(f(0, [0.0], [90.0], [])[0])
    assert rate == pytest.approx(t.pitch_rate_max)          # rate-limited
    assert float(f(0, [t.pitch_max], [90.0], [])[0]) == 0.0  # range-limited reference
    assert float(f(0, [5.0], [5.0], [])[0]) == 0.0           # flat at its reference
    assert float(f(0, [5.0], [5.05], [])[0]) == pytest.approx(0.05 / t.pitch_tau)


def test_closed_loop_jacobian_at_e_mode_point(params60):
    m = build_closed_loop(params60)
    x0, inp = initial_state(m, params60, 12.0, "E")
    comp = m.component
    _check(comp, x0 * 1.001, _inputs_vector(12.0, inp))
