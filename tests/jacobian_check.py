"""Shared test helper: CasADi Jacobians against central finite differences."""

import casadi as ca
import numpy as np


def check_jacobian(comp, x, u, rtol=1e-5, outputs=True):
    """Assert that d[ode; y]/d[x; u] (or d ode/d[x; u] with ``outputs=False``) of a component
    equals central finite differences at ``(x, u)``, row-wise relative to the largest entry."""
    z = ca.vertcat(comp.xs, comp.us)
    expr = ca.vertcat(comp.ode_vec, comp.y_vec) if outputs else comp.ode_vec
    f = ca.Function("f", [z], [expr])
    z0 = np.concatenate([np.asarray(x, float).ravel(), np.asarray(u, float).ravel()])
    jac = np.array(ca.Function("j", [z], [ca.jacobian(expr, z)])(z0))
    fd = np.zeros_like(jac)
    for k in range(z0.size):
        h = 1e-6 * max(1.0, abs(z0[k]))
        e = np.zeros_like(z0)
        e[k] = h
        fd[:, k] = (np.array(f(z0 + e)) - np.array(f(z0 - e))).ravel() / (2 * h)
    assert np.all(np.isfinite(jac))
    scale = np.abs(jac).max(axis=1, keepdims=True) + 1e-12
    names = (*comp.x, *comp.u)
    err = np.abs(jac - fd) / scale
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() < rtol, f"{comp.name}: d(row {worst[0]})/d{names[worst[1]]} off by {err.max():.2e}"
    return jac


def check_jacobian_at(comp, point, rtol=1e-5):
    """:func:`check_jacobian` at a point given as ``{signal name: value}``."""
    return check_jacobian(comp, [point[n] for n in comp.x], [point[n] for n in comp.u], rtol)
