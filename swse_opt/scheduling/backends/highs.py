"""HiGHS (highspy): a quiet instance and the backend of a :class:`~..transcription.Transcription`.

Used by the convex scheduler (``backend="highs"``), the MILP scheduler, the storage-free LP of
:mod:`..available_lp` and the clairvoyant bound of :mod:`..bound`.
"""

from __future__ import annotations

import numpy as np

from ...errors import SchedulerError
from ..transcription import Transcription

__all__ = ["HighsBackend", "quiet_highs"]


def quiet_highs():
    """A ``highspy.Highs`` with its output off, and without the licence banner that the first
    instance in a process prints from C++ straight to the standard output (file descriptor 1 is
    pointed at ``os.devnull`` while it is built; Python's ``sys.stdout`` is flushed first)."""
    import os
    import sys

    import highspy

    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno() if hasattr(sys.stdout, "fileno") else 1
    except (OSError, ValueError):        # a captured stdout (pytest, notebooks) has no fd
        fd = 1
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            h = highspy.Highs()
    finally:
        os.dup2(saved, fd)
        os.close(saved)
    h.setOptionValue("output_flag", False)
    return h


class HighsBackend:
    """A :class:`Transcription` passed to HiGHS once; bounds and costs updated per solve.

    Parameters
    ----------
    tr : Transcription
    time_limit_s : float, optional
        HiGHS time limit (s).
    mip_rel_gap : float
        Relative MIP gap.
    """

    def __init__(self, tr: Transcription, time_limit_s: float | None = None,
                 mip_rel_gap: float = 1e-6):
        import highspy

        self.tr = tr
        h = quiet_highs()
        if time_limit_s is not None:
            h.setOptionValue("time_limit", float(time_limit_s))
        h.setOptionValue("mip_rel_gap", float(mip_rel_gap))
        lp = highspy.HighsLp()
        A = tr.A.tocsc()
        lp.num_col_, lp.num_row_ = tr.n_var, A.shape[0]
        lp.col_cost_ = tr.q
        lp.col_lower_, lp.col_upper_ = tr.col_lo, tr.col_hi
        lp.row_lower_, lp.row_upper_ = tr.row_lo, tr.row_hi
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr
        lp.a_matrix_.index_ = A.indices
        lp.a_matrix_.value_ = A.data
        self.mip = bool(np.any(tr.integrality))
        if self.mip:
            lp.integrality_ = [highspy.HighsVarType.kInteger if i else
                               highspy.HighsVarType.kContinuous for i in tr.integrality]
        model = highspy.HighsModel()
        model.lp_ = lp
        if tr.is_qp:
            if self.mip:
                raise SchedulerError("HiGHS cannot solve a mixed-integer QP: set ke_weight=0")
            H = _lower(tr.P)
            model.hessian_.dim_ = tr.n_var
            model.hessian_.format_ = highspy.HessianFormat.kTriangular
            model.hessian_.start_ = H.indptr
            model.hessian_.index_ = H.indices
            model.hessian_.value_ = H.data
        h.passModel(model)
        self.h = h
        self._idx_c = np.arange(tr.n_var, dtype=np.int32)
        self._idx_r = np.arange(A.shape[0], dtype=np.int32)
        self._kOptimal = highspy.HighsModelStatus.kOptimal

    def solve(self):
        """Solve with the transcription's current data.

        Returns
        -------
        (x, status, objective) : (numpy.ndarray, str, float)
            ``status`` is ``"optimal"`` or the HiGHS model status text.
        """
        tr, h = self.tr, self.h
        n, m = tr.n_var, self._idx_r.size
        h.changeColsCost(n, self._idx_c, tr.q)
        h.changeColsBounds(n, self._idx_c, tr.col_lo, tr.col_hi)
        h.changeRowsBounds(m, self._idx_r, tr.row_lo, tr.row_hi)
        h.run()
        ms = h.getModelStatus()
        if ms != self._kOptimal and not self.mip:   # a stale hot start can fail: solve afresh
            h.clearSolver()
            h.run()
            ms = h.getModelStatus()
        info = h.getInfo()
        self.dual_bound = float(info.mip_dual_bound) if self.mip else float("nan")
        self.mip_gap = float(info.mip_gap) if self.mip else 0.0
        x = np.asarray(h.getSolution().col_value, dtype=float)
        if ms != self._kOptimal or x.size != n:
            return x, h.modelStatusToString(ms), float("nan")
        ax = tr.A @ x
        viol = max(float(np.max(tr.row_lo - ax, initial=0.0)),
                   float(np.max(ax - tr.row_hi, initial=0.0)))
        if viol > 1e-6:
            return x, f"row infeasibility {viol:.3g} in the returned solution", float("nan")
        return x, "optimal", tr.objective(x)


def _lower(P):
    import scipy.sparse as sp

    return sp.tril(P, format="csc")
