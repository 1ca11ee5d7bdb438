"""Solver backends of the scheduling transcription, one module per solver.

* :mod:`.ipm`: the banded interior-point QP (numba), the convex scheduler's default;
* :mod:`.osqp`: OSQP on the scipy.sparse standard form;
* :mod:`.highs`: HiGHS (LP, QP, MILP), also used by the MILP scheduler, the storage-free LP and
  the clairvoyant bound;
* :mod:`.cvxpy`: the same problem written independently in cvxpy.

Each backend takes a :class:`~swse_opt.scheduling.transcription.Transcription` (the cvxpy model
its :class:`~swse_opt.scheduling.problem.SchedulingProblem`) and offers
``solve() -> (x, status, objective)``. Nothing is imported here: a solver library is loaded only
when its module is.
"""
