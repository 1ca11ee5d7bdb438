"""OSQP directly on the scipy.sparse form of a :class:`~..transcription.Transcription`."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..transcription import Transcription

__all__ = ["OsqpBackend"]


class OsqpBackend:
    """OSQP on a :class:`Transcription`; variable bounds become identity rows.

    Parameters
    ----------
    tr : Transcription
    eps : float
        ``eps_abs = eps_rel``.
    polish : bool
    max_iter : int
    warm_start : bool
        Start from the previous solution shifted by one step.
    """

    def __init__(self, tr: Transcription, eps: float = 1e-7, polish: bool = True,
                 max_iter: int = 40000, warm_start: bool = True):
        import osqp

        self.tr = tr
        n = tr.n_var
        self._A = sp.vstack([tr.A, sp.identity(n, format="csc")], format="csc")
        P = sp.triu(tr.P, format="csc")
        self.s = osqp.OSQP()
        self.s.setup(P, tr.q, self._A, self._l(), self._u(), eps_abs=eps, eps_rel=eps,
                     polishing=polish, warm_starting=warm_start, max_iter=max_iter,
                     verbose=False)
        self.warm = warm_start
        self._x = None
        self.info = None

    def _l(self):
        return np.r_[self.tr.row_lo, self.tr.col_lo]

    def _u(self):
        return np.r_[self.tr.row_hi, self.tr.col_hi]

    def reset(self) -> None:
        """Drop the warm start."""
        self._x = None

    def solve(self):
        """Solve with the transcription's current data; returns ``(x, status, objective)``."""
        tr = self.tr
        self.s.update(q=tr.q, l=self._l(), u=self._u())
        if self.warm and self._x is not None:
            m = tr.A.shape[0]
            y = np.r_[tr.shifted_dual(self._y[:m]), tr.shifted(self._y[m:])]
            self.s.warm_start(x=tr.shifted(self._x), y=y)
        res = self.s.solve(raise_error=False)
        self.info = res.info
        if res.info.status_val != 1:
            self._x = None
            return res.x, f"OSQP: {res.info.status}", float("nan")
        self._x = np.asarray(res.x, dtype=float)
        self._y = np.asarray(res.y, dtype=float)
        return self._x, "optimal", tr.objective(self._x)
