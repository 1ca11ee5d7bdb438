"""Composition by signal name, flat runs and Jacobians of the closed loop."""

import casadi as ca
import numpy as np
import pytest

from swse_opt.components.base import Component, Signals
from swse_opt.simulation import build_closed_loop, initial_state
from swse_opt.simulation.closed_loop import RUNNING_INTEGRALS
from swse_opt.simulation.run import _inputs_vector
from swse_opt.system import compose


def _leaf(name, out, inp):
    s = Signals()
    x = s(f"x_{name}", "-")
    u = s(inp, "-")
    return Component.build(name, s, x=(f"x_{name}",), u=(inp,), ode={f"x_{name}": u - x},
                           y={out: 2 * x})


def test_compose_connects_by_name_and_rejects_loops():
    a, b = _leaf("a", "ya", "yb"), _leaf("b", "yb", "ext")
    c = compose("ab", [a, b])
    assert c.u == ("ext",) and c.x == ("x_a", "x_b")
    f = c.function()
    ode = np.asarray(f(0, [1.0, 3.0], [5.0], [])[0]).ravel()
    np.testing.assert_allclose(ode, [2 * 3.0 - 1.0, 5.0 - 3.0])
    s = Signals()
    u = s("p", "-")
    loop1 = Component.build("l1", s, u=("p",), y={"q": u})
    s2 = Signals()
    u2 = s2("q", "-")
    loop2 = Component.build("l2", s2, u=("q",), y={"p": u2})
    with pytest.raises(ValueError, match="algebraic loop"):
        compose("loop", [loop1, loop2])


@pytest.mark.parametrize("pset, v, mode", [("paper-1p5mw", 9.0, "N"), ("paper-1p5mw", 11.0, "N"),
                                           ("paper-1p5mw-ael60", 12.0, "E")])
def test_flat_run(pset, v, mode):
    from swse_opt import load_params

    p = load_params(pset)
    m = build_closed_loop(p)
    x0, inp = initial_state(m, p, v, mode)
    u = _inputs_vector(v, inp)
    ode = np.asarray(m.f(0, x0, u, [])[0]).ravel()
    scale = np.array([m.x_nominal[n] for n in m.x])
    integ = [m.x.index(n) for n in RUNNING_INTEGRALS if n in m.x]
    dyn = np.delete(ode / scale, integ)
    assert np.max(np.abs(dyn)) < 1e-9


def test_closed_loop_jacobian_vs_finite_differences(params):
    m = build_closed_loop(params)
    x0, inp = initial_state(m, params, 10.0, "N")
    u = _inputs_vector(10.0, inp)
    c = m.component
    J = np.asarray(ca.Function("J", [c.xs, c.us], [ca.jacobian(c.ode_vec, c.xs)])(x0, u))
    scale = np.array([m.x_nominal[n] for n in m.x])
    x1 = x0 + 1e-3 * scale   # away from the equilibrium, off any kink
    J = np.asarray(ca.Function("J", [c.xs, c.us], [ca.jacobian(c.ode_vec, c.xs)])(x1, u))
    for i in range(len(x0)):
        h = 1e-6 * scale[i]
        xp, xm = x1.copy(), x1.copy()
        xp[i] += h
        xm[i] -= h
        col = (np.asarray(m.f(0, xp, u, [])[0]).ravel()
               - np.asarray(m.f(0, xm, u, [])[0]).ravel()) / (2 * h)
        np.testing.assert_allclose(J[:, i], col, rtol=1e-4, atol=1e-6 * np.max(np.abs(col)) + 1e-9)


def test_stable_equilibrium(params):
    m = build_closed_loop(params)
    x0, inp = initial_state(m, params, 9.0, "N")
    c = m.component
    A = np.asarray(ca.Function("A", [c.xs, c.us], [ca.jacobian(c.ode_vec, c.xs)])(
        x0, _inputs_vector(9.0, inp)))
    keep = [i for i, n in enumerate(m.x) if n not in RUNNING_INTEGRALS]
    eig = np.linalg.eigvals(A[np.ix_(keep, keep)])
    assert np.max(eig.real) < 0
