"""Integration of the full-fidelity closed loop (choice by measurement, see
``benchmarks/bench_simulation.py``).

The electrical modes are fast (rotor-current and LSC loops at 0.7-1 krad/s, the filter
capacitor with the transformer leakage near 6 krad/s, the rectifier direction stiffer still at
light load) while the supervisor samples at 10 ms: the default is CasADi's ``cvodes`` (BDF,
variable order and step, exact sparse Jacobian) per supervisory sample inside the same
``mapaccum`` sample map as the reduced model, with relative and absolute tolerance
:data:`DEFAULT_TOL` on the states scaled by their nominal values.
"""

from __future__ import annotations

from ..params import SystemParams
from .full_loop import build_full_loop
from .run import Stepper

__all__ = ["full_stepper", "DEFAULT_METHOD", "DEFAULT_TOL"]

DEFAULT_METHOD = "cvodes"
DEFAULT_TOL = 1e-6


def full_stepper(p: SystemParams, method: str | None = None, tol: float = DEFAULT_TOL,
                 **options) -> Stepper:
    """Stepper of the full-fidelity closed loop of ``p``.

    Parameters
    ----------
    method : {"cvodes", "idas", "rk"}, optional
        Default :data:`DEFAULT_METHOD`.
    tol : float
        Relative and absolute tolerance (scaled states) of the variable-step methods.
    options
        Passed to :meth:`Stepper.build` (e.g. ``substep`` for ``"rk"``).
    """
    model = build_full_loop(p)
    return Stepper.build(model, p.supervisor.sample, method or DEFAULT_METHOD, tol=tol,
                         **options)
