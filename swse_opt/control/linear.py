"""Linearization of the closed loop at a steady operating point, as a python-control system.

The reduced closed loop of :mod:`swse_opt.simulation.closed_loop` is one CasADi ODE, so its
Jacobians are exact (no finite differences, which python-control's ``linearize`` would take with
an absolute step of 1e-6 on states of 1e3 V and 1e3 A). The running integrals (hydrogen, DFIG
energy) and states that do not move (a PI integrator with zero integral gain) are not dynamics
and are dropped; states keep their names and units
(``u_dc2`` in V, ``i_L*`` in A, powers in pu, pitch in deg).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SwseError
from ..params import SystemParams
from ..simulation import initial_state
from ..simulation.closed_loop import RUNNING_INTEGRALS, SUPERVISORY_INPUTS

__all__ = ["LinearModel", "linearize", "linearize_at", "DEFAULT_INPUTS", "DEFAULT_OUTPUTS"]

DEFAULT_INPUTS = ("v_wind", "p_ael_ref", "beta_ext")
"""Continuous supervisory inputs kept by default (m/s, pu, deg)."""
DEFAULT_OUTPUTS = ("u_ac_pu", "omega_pu", "p_dfig_pu", "p_ael_pu", "u_dc2_V")
_RUNNING = RUNNING_INTEGRALS


@dataclass(frozen=True)
class LinearModel:
    """A linearized closed loop.

    Attributes
    ----------
    ss : control.StateSpace
        ``dx = A x + B u, y = C x + D u`` in deviations from the operating point, with state,
        input and output names.
    x0 : dict
        Operating point (state name -> value, units of the state).
    u0 : dict
        Input values at the operating point.
    y0 : dict
        Output values at the operating point.
    mode : str
        ``"N"`` or ``"E"``.
    v_wind : float
        Wind speed (m/s).
    """

    ss: object
    x0: dict
    u0: dict
    y0: dict
    mode: str
    v_wind: float

    def poles(self) -> np.ndarray:
        """Eigenvalues of A (1/s)."""
        return np.linalg.eigvals(self.ss.A)

    def is_stable(self, tol: float = 1e-9) -> bool:
        """All poles strictly in the left half plane (real part below ``-tol``)."""
        return bool(np.all(self.poles().real < -tol))

    def least_damped(self) -> tuple[float, complex]:
        """``(zeta, pole)`` of the pole with the smallest damping ratio (real poles: 1 or -1)."""
        p = self.poles()
        z = -p.real / np.maximum(np.abs(p), 1e-300)
        i = int(np.argmin(z))
        return float(z[i]), complex(p[i])


def _check_names(comp, inputs, outputs):
    bad_u = [n for n in inputs if n not in SUPERVISORY_INPUTS]
    bad_y = [n for n in outputs if n not in comp.y]
    if bad_u or bad_y:
        raise SwseError(f"unknown input(s) {bad_u} / output(s) {bad_y}; inputs are "
                        f"{list(SUPERVISORY_INPUTS)}, outputs {list(comp.y)}")


def linearize(params: SystemParams, v_wind: float, mode: str = "N",
              inputs=DEFAULT_INPUTS, outputs=DEFAULT_OUTPUTS,
              fidelity: str = "reduced") -> LinearModel:
    """Linearize the closed loop at its steady state at ``v_wind`` (m/s) in ``mode``.

    Parameters
    ----------
    params : SystemParams
    v_wind : float
        Wind speed (m/s) of the operating point.
    mode : {"N", "E"}
        N-mode (MPPT, the IPBC holds the voltage) or E-mode (droop, the electrolyzer at its
        reference).
    inputs : sequence of str
        Supervisory inputs to keep (of :data:`~swse_opt.simulation.closed_loop.SUPERVISORY_INPUTS`).
    outputs : sequence of str
        Closed-loop outputs to keep (names of ``build_closed_loop(params).y``).
    fidelity : {"reduced", "full"}
        Closed loop to linearize: the reduced model or the full-fidelity electrical model
        (:func:`swse_opt.simulation.full_loop.build_full_loop`).

    Returns
    -------
    LinearModel

    Raises
    ------
    SwseError
        No steady state at that wind and mode, or an unknown input/output name.
    """
    if mode not in ("N", "E"):
        raise SwseError(f"mode = {mode!r} is not 'N' or 'E'")
    from .loops import build_model, loops_of

    loops_of(fidelity)                      # a clear error for an unavailable fidelity
    model = build_model(fidelity, params)
    _check_names(model.component, inputs, outputs)
    x0, inp = initial_state(model, params, float(v_wind), mode)
    u0 = np.array([float(v_wind) if n == "v_wind" else float(getattr(inp, n))
                   for n in SUPERVISORY_INPUTS])
    return linearize_at(model, x0, u0, mode, inputs, outputs)


_JACOBIANS: dict = {}


def _jacobian_function(model, keep: tuple, inputs: tuple, outputs: tuple) -> ca.Function:
    """``(x, u) -> (A, B, C, D, f, y)`` for ``model``, built once per model and selection
    (the model is kept referenced with it, so its ``id`` is not reused)."""
    key = (id(model), keep, inputs, outputs)
    hit = _JACOBIANS.get(key)
    if hit is not None:
        return hit[1]
    comp = model.component
    X, U = ca.SX.sym("x", len(comp.x)), ca.SX.sym("u", len(SUPERVISORY_INPUTS))
    ode, _, y = model.f(0.0, X, U, ca.SX(0, 1))
    iu = [SUPERVISORY_INPUTS.index(n) for n in inputs]
    y_names = list(comp.y)
    iy = [y_names.index(n) for n in outputs]
    Xk, Uk = X[list(keep)], U[iu]
    fx = ca.vertcat(*[ode[i] for i in keep])
    fy = ca.vertcat(*[y[i] for i in iy])
    jac = ca.Function("linearization", [X, U], [ca.jacobian(fx, Xk), ca.jacobian(fx, Uk),
                                      ca.jacobian(fy, Xk), ca.jacobian(fy, Uk), fx, fy])
    if len(_JACOBIANS) > 32:
        _JACOBIANS.clear()
    _JACOBIANS[key] = (model, jac)
    return jac


def linearize_at(model, x0, u0, mode: str, inputs=DEFAULT_INPUTS, outputs=DEFAULT_OUTPUTS
                 ) -> LinearModel:
    """Linearize ``model`` (a :class:`~swse_opt.simulation.ClosedLoopModel`) at the steady state
    ``x0`` with supervisory inputs ``u0`` (:data:`SUPERVISORY_INPUTS` order).

    Raises
    ------
    SwseError
        ``x0`` is not steady.
    """
    import control as ct

    comp = model.component
    _check_names(comp, inputs, outputs)
    v_wind = float(u0[SUPERVISORY_INPUTS.index("v_wind")])
    from .loops import drop_constant_states

    neutral = getattr(model, "neutral", ())
    keep = [i for i, n in enumerate(comp.x) if n not in _RUNNING and n not in neutral]
    jac = _jacobian_function(model, tuple(keep), tuple(inputs), tuple(outputs))
    A, B, C, D, f0, y0 = (np.asarray(m, dtype=float) for m in jac(x0, u0))
    resid = float(np.max(np.abs(f0)))
    scale = np.array([model.x_nominal[comp.x[i]] for i in keep])
    if not np.all(np.isfinite(A)) or resid > 1e-6 * float(np.max(scale)):
        raise SwseError(f"operating point at {v_wind:g} m/s ({mode}) is not steady "
                        f"(largest state derivative {resid:.3g})")
    A, B, C, names = drop_constant_states(A, B, C, [comp.x[i] for i in keep])
    keep = [comp.x.index(n) for n in names]
    ss = ct.ss(A, B, C, D, states=names, inputs=list(inputs), outputs=list(outputs),
               name=f"swse_{mode}_{v_wind:g}".replace(".", "p"))
    return LinearModel(ss, {comp.x[i]: float(x0[i]) for i in keep},
                       {n: float(u0[SUPERVISORY_INPUTS.index(n)]) for n in inputs},
                       dict(zip(outputs, y0.ravel().tolist(), strict=True)), mode,
                       float(v_wind))
