"""Integration settings of the full-fidelity closed loop (chosen by measurement,
``benchmarks/bench_full.py``, run by ``benchmarks/bench_simulation.py``).

The electrical modes are fast (rotor-current and LSC loops at 0.7-1 krad/s, the filter
capacitor with the transformer leakage near 6 krad/s, the rectifier direction stiffer still at
light load) while the supervisor samples at 10 ms: the default is CasADi's ``cvodes`` (BDF,
variable order and step, exact sparse Jacobian) per supervisory sample inside the same
``mapaccum`` sample map as the reduced model, with relative and absolute tolerance
:data:`DEFAULT_TOL` on the states scaled by their nominal values and a first step of half a
sample (:data:`DEFAULT_OPTIONS`): cvodes' default first step is tiny, and at every sample it
restarts (the supervisor's inputs are piecewise constant), so most of its steps went into
growing the step again; measured on case 5, 6.7 s -> 1.5-2 s, with the deviation from a 1e-10
reference 2.4e-5 pu (1e-7) instead of 2.7e-4 (1e-6, default first step).
:func:`swse_opt.simulation.run.build_stepper` applies them.
"""

from __future__ import annotations

__all__ = ["DEFAULT_METHOD", "DEFAULT_TOL", "DEFAULT_OPTIONS"]

DEFAULT_METHOD = "cvodes"
DEFAULT_TOL = 1e-7
DEFAULT_OPTIONS = {"step0": 5e-3}
"""cvodes options (s): first step of each supervisory sample."""
