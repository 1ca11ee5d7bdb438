"""Every symbolic component: CasADi Jacobians of (ode, y) against central finite differences."""

import numpy as np
import pytest
from jacobian_check import check_jacobian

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
    check_jacobian(comp, x, u, rtol=2e-5)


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
    check_jacobian(comp, x0 * 1.001, _inputs_vector(12.0, inp), rtol=2e-5)
