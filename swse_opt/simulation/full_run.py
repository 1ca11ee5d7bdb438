"""Integration of the full-fidelity closed loop (choice by measurement, see
``benchmarks/bench_simulation.py``).

The electrical modes are fast (rotor-current and LSC loops at 0.7-1 krad/s, the filter
capacitor with the transformer leakage near 6 krad/s, the rectifier direction stiffer still at
light load) while the supervisor samples at 10 ms: the default is CasADi's ``cvodes`` (BDF,
variable order and step, exact sparse Jacobian) per supervisory sample inside the same
``mapaccum`` sample map as the reduced model, with relative and absolute tolerance
:data:`DEFAULT_TOL` on the states scaled by their nominal values.

:func:`swse_opt.simulation.run.full_stepper` builds the stepper with these defaults (it lives
beside ``build_stepper``, so this module imports nothing of ``run``).
"""

from __future__ import annotations

__all__ = ["DEFAULT_METHOD", "DEFAULT_TOL"]

DEFAULT_METHOD = "cvodes"
DEFAULT_TOL = 1e-6
