"""A banded interior-point QP solver for the scheduling transcription (numba-compiled).

The rolling-horizon problem of :mod:`..transcription` is a QP with a diagonal Hessian whose
constraints couple only neighbouring steps: ordered step by step, the Newton matrix
``P + G' diag(lambda / z) G`` of an interior-point method is *banded* (half-bandwidth 3 for the
default problem: power, kinetic energy and slack per step). :func:`solve_banded_qp` runs
Mehrotra's predictor-corrector on

    minimise 1/2 x' diag(P) x + q' x   subject to   G x <= h,  lo <= x <= hi

with a banded Cholesky factorisation per iteration (``O(N kd^2)``), in one call into compiled
code; the sparse products and the per-row updates dominate, not the factorisation. Rows with
``h_i = +inf`` are absent for that solve (their multipliers are 0), so one ``G`` serves every
forecast. The variable bounds are not rows of ``G``: they add ``lambda / z`` to the diagonal of
the Newton matrix, and a variable with equal bounds (the ``p = 0`` steps of a fixed stop
pattern, :meth:`~..transcription.Transcription.fix_pattern`) is held at that value and left out
of the Newton step (as two opposite inequalities, a box without interior, it had cost 40-60
iterations). :class:`IpmBackend` puts a :class:`~..transcription.Transcription` (``l <= A x <=
u``, bounds) into that form once, reorders the variables by step and warm-starts from the
previous solution shifted by one step, the shift and the starting slacks computed inside the
compiled call (the default scheduler's 36-step QP: about 11 warm-started iterations).

This is the structure HPIPM exploits with its Riccati recursion; through CasADi's ``conic``
interface that solver took 11 ms here (1.7 ms of fixed overhead, 0.45 ms per iteration), and
CasADi's generic ``ipqp`` 20 ms, so the couple of hundred lines below are compiled with numba
instead.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.sparse as sp

from ...errors import SchedulerError

__all__ = ["solve_banded_qp", "IpmBackend", "band_width"]

try:  # numba is a dependency; the fallback keeps the module importable for docs builds
    import numba as _nb

    def _jit(f):
        return _nb.njit(cache=True, fastmath=True, nogil=True, error_model="numpy")(f)
except ImportError:  # pragma: no cover - exercised only without numba
    _nb = None

    def _jit(f):
        return f


STATUS = {0: "optimal", 1: "max-iterations", 2: "not positive definite", 3: "step collapsed"}
"""Status codes of :func:`solve_banded_qp`."""


@_jit
def _gx(indptr, indices, data, x, out):
    """``out = G x`` (CSR)."""
    for i in range(indptr.size - 1):
        t = 0.0
        for a in range(indptr[i], indptr[i + 1]):
            t += data[a] * x[indices[a]]
        out[i] = t


@_jit
def _gtv(indptr, indices, data, v, out):
    """``out = G' v`` (CSR)."""
    out[:] = 0.0
    for i in range(indptr.size - 1):
        vi = v[i]
        for a in range(indptr[i], indptr[i + 1]):
            out[indices[a]] += data[a] * vi


@_jit
def _pairs(indptr, indices, data, kd1):
    """The terms of ``G' diag(w) G``'s lower band, one per pair of entries ``b <= a`` of a row:
    the row, the flat position in the band storage of :func:`_assemble` and the product of the
    two entries (the structure is the same at every iteration of a solve)."""
    cnt = 0
    for i in range(indptr.size - 1):
        k = indptr[i + 1] - indptr[i]
        cnt += k * (k + 1) // 2
    prow, ppos, pval = np.empty(cnt, np.int64), np.empty(cnt, np.int64), np.empty(cnt)
    e = 0
    for i in range(indptr.size - 1):
        for a in range(indptr[i], indptr[i + 1]):
            for b in range(indptr[i], a + 1):       # indices sorted: cb <= ca
                prow[e] = i
                ppos[e] = indices[b] * kd1 + indices[a] - indices[b]
                pval[e] = data[a] * data[b]
                e += 1
    return prow, ppos, pval


@_jit
def _assemble(flat, kd1, pdiag, reg, prow, ppos, pval, w, wb):
    """Lower band of ``diag(P) + reg I + diag(wb) + G' diag(w) G`` into ``flat``, the row-major
    storage of ``ab`` (row j holds column j's band: ``ab[j, d] = M[j + d, j]``), from the terms
    of :func:`_pairs`; ``wb`` is the bounds' part."""
    flat[:] = 0.0
    for j in range(pdiag.size):
        flat[j * kd1] = pdiag[j] + reg + wb[j]
    for e in range(prow.size):
        flat[ppos[e]] += w[prow[e]] * pval[e]


@_jit
def _cholesky(ab):
    """In-place banded Cholesky (lower, storage of :func:`_assemble`); False if not PD."""
    n, kd1 = ab.shape
    kd = kd1 - 1
    for j in range(n):
        s = ab[j, 0]
        for k in range(max(0, j - kd), j):
            s -= ab[k, j - k] * ab[k, j - k]
        if not s > 0.0:
            return False
        ljj = math.sqrt(s)
        ab[j, 0] = ljj
        for i in range(j + 1, min(n, j + kd1)):
            t = ab[j, i - j]
            for k in range(max(0, i - kd), j):
                t -= ab[k, i - k] * ab[k, j - k]
            ab[j, i - j] = t / ljj
    return True


@_jit
def _chol_solve(ab, b):
    """Solve ``L L' x = b`` in place with the factor of :func:`_cholesky`."""
    n, kd1 = ab.shape
    kd = kd1 - 1
    for j in range(n):
        t = b[j]
        for k in range(max(0, j - kd), j):
            t -= ab[k, j - k] * b[k]
        b[j] = t / ab[j, 0]
    for j in range(n - 1, -1, -1):
        t = b[j]
        for i in range(j + 1, min(n, j + kd1)):
            t -= ab[j, i - j] * b[i]
        b[j] = t / ab[j, 0]


@_jit
def _direction(ab, indptr, indices, data, sgn, fixed, rd, rp, rc, z, iz, il, w, dx, dz, dl,
               tmp_m):
    """Newton direction for the complementarity right-hand side ``rc``, with the factor of
    ``P + G' W G + bounds`` in ``ab``; ``iz, il`` are the reciprocals of slacks and
    multipliers. Rows ``m .. m + 2 n`` are the bounds (``sgn`` * ``x_j <= ...``: upper, then
    lower; an absent bound has ``w = rc = 0``)."""
    m, n = indptr.size - 1, dx.size
    for i in range(z.size):
        tmp_m[i] = w[i] * rp[i] + rc[i] * iz[i]
    _gtv(indptr, indices, data, tmp_m, dx)
    for j in range(n):
        dx[j] = 0.0 if fixed[j] else -rd[j] - dx[j] - tmp_m[m + j] + tmp_m[m + n + j]
    _chol_solve(ab, dx)
    _gx(indptr, indices, data, dx, tmp_m)
    for j in range(n):
        tmp_m[m + j] = dx[j]
        tmp_m[m + n + j] = -dx[j]
    for i in range(z.size):
        dl[i] = w[i] * (tmp_m[i] + rp[i]) + rc[i] * iz[i]
        dz[i] = (rc[i] - z[i] * dl[i]) * il[i]
    for i in range(m, z.size):
        if sgn[i] == 0.0:
            dl[i] = 0.0
            dz[i] = 0.0


@_jit
def _fixed(h, m, n, x):
    """Variables whose bounds (rows ``m + j`` and ``m + n + j`` of ``h``) are equal, set there."""
    out = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        hi, nlo = h[m + j], h[m + n + j]
        if hi < 1e300 and nlo < 1e300 and hi == -nlo:
            out[j] = True
            x[j] = hi
    return out


@_jit
def _pin(ab, fixed):
    """Row and column ``j`` of the banded matrix the identity's for every fixed ``j``."""
    n, kd1 = ab.shape
    for j in range(n):
        if fixed[j]:
            for d in range(kd1):
                ab[j, d] = 0.0
            for k in range(max(0, j - kd1 + 1), j):
                ab[k, j - k] = 0.0
            ab[j, 0] = 1.0


@_jit
def _max_step(z, dz, lam, dl):
    """Largest step in (0, 1] keeping ``z, lam >= 0``."""
    a = 1.0
    for i in range(z.size):
        if dz[i] < 0.0 and a * -dz[i] > z[i]:
            a = -z[i] / dz[i]
        if dl[i] < 0.0 and a * -dl[i] > lam[i]:
            a = -lam[i] / dl[i]
    return a


@_jit
def _ipm_core(indptr, indices, data, pdiag, q, h, x, z, lam, kd, tol, max_iter, reg):
    """Mehrotra predictor-corrector on ``min 1/2 x'Px + q'x, G x + z = h, z >= 0``.

    ``h`` (and ``z, lam``) hold the ``m`` rows of the CSR ``G`` followed by ``2 n`` bound rows
    (``x_j <= h[m + j]``, ``-x_j <= h[m + n + j]``); a bound row with ``h >= 1e300`` is absent
    (its multiplier 0). A variable with equal bounds is fixed there (its bound rows absent, its
    Newton direction 0: a box of zero width has no interior, and as two opposite inequalities
    it took an interior point 40-60 iterations). All CSR rows are present. ``x, z, lam`` hold
    the start and receive the result. Returns (iterations, status code of :data:`STATUS`).
    """
    n, m = q.size, indptr.size - 1
    mt = h.size
    sgn = np.ones(mt)
    fixed = _fixed(h, m, n, x)
    qn, hn, cnt = 0.0, 0.0, m
    for j in range(n):
        qn = max(qn, abs(q[j]))
    for i in range(mt):
        if i >= m and (not h[i] < 1e300 or fixed[(i - m) % n]):
            sgn[i] = 0.0
            z[i], lam[i] = 1.0, 0.0
        else:
            hn = max(hn, abs(h[i]))
            if i >= m:
                cnt += 1
    for j in range(n):
        sgn[m + n + j] = -sgn[m + n + j]
    mm = max(cnt, 1)
    flat = np.zeros(n * (kd + 1))
    ab = flat.reshape((n, kd + 1))
    prow, ppos, pval = _pairs(indptr, indices, data, kd + 1)
    rd, rp, rc, w = np.empty(n), np.zeros(mt), np.zeros(mt), np.zeros(mt)
    iz, il, tmp_m, wb = np.ones(mt), np.ones(mt), np.empty(mt), np.empty(n)
    dxa, dza, dla = np.empty(n), np.zeros(mt), np.zeros(mt)
    dx, dz, dl = np.empty(n), np.zeros(mt), np.zeros(mt)
    it, status = 0, 1
    while True:
        _gtv(indptr, indices, data, lam[:m], rd)
        e_d = 0.0
        for j in range(n):
            rd[j] += pdiag[j] * x[j] + q[j] + lam[m + j] - lam[m + n + j]
            if fixed[j]:
                rd[j] = 0.0
            e_d = max(e_d, abs(rd[j]))
        _gx(indptr, indices, data, x, rp)
        for j in range(n):
            rp[m + j] = x[j]
            rp[m + n + j] = -x[j]
        mu, e_p = 0.0, 0.0
        for i in range(mt):
            if sgn[i] != 0.0:
                rp[i] += z[i] - h[i]
                e_p = max(e_p, abs(rp[i]))
                mu += z[i] * lam[i]
            else:
                rp[i] = 0.0
        mu /= mm
        if e_d <= tol * (1.0 + qn) and e_p <= tol * (1.0 + hn) and mu <= tol:
            status = 0
            break
        if it >= max_iter:
            break
        for i in range(mt):
            if sgn[i] != 0.0:
                iz[i] = 1.0 / z[i]
                il[i] = 1.0 / lam[i]
                w[i] = lam[i] * iz[i]
                rc[i] = -z[i] * lam[i]
        for j in range(n):
            wb[j] = w[m + j] + w[m + n + j]
        _assemble(flat, kd + 1, pdiag, reg, prow, ppos, pval, w, wb)
        _pin(ab, fixed)
        if not _cholesky(ab):
            status = 2
            break
        _direction(ab, indptr, indices, data, sgn, fixed, rd, rp, rc, z, iz, il, w, dxa, dza,
                   dla, tmp_m)
        aa = _max_step(z, dza, lam, dla)
        mua = 0.0
        for i in range(mt):
            mua += (z[i] + aa * dza[i]) * (lam[i] + aa * dla[i]) * abs(sgn[i])
        mua /= mm
        sig = min((mua / mu) ** 3, 1.0) if mu > 0 else 0.0
        for i in range(mt):
            if sgn[i] != 0.0:
                rc[i] = -z[i] * lam[i] + sig * mu - dza[i] * dla[i]
        _direction(ab, indptr, indices, data, sgn, fixed, rd, rp, rc, z, iz, il, w, dx, dz, dl,
                   tmp_m)
        a = 0.99 * _max_step(z, dz, lam, dl)
        if a < 1e-12:
            status = 3
            break
        for j in range(n):
            x[j] += a * dx[j]
        for i in range(mt):
            z[i] += a * dz[i]
            lam[i] += a * dl[i]
        it += 1
    return it, status


@_jit
def _ipm(indptr, indices, data, pdiag, q, h, x, z, lam, kd, tol, max_iter, reg, margin,
         start):
    """:func:`_ipm_core` on the CSR rows present (``h < inf``), compressed once per solve;
    ``h, z, lam`` of the full row set followed by the ``2 n`` bound rows, results out (absent
    rows: ``z = 1``, ``lam = 0``). ``start``: 0 keep ``z, lam``; 1 cold (``lam = 1``), 2 warm
    (``lam >= margin``); both set the slacks ``max(h - G x, margin)`` first."""
    n = x.size
    m = indptr.size - 1
    if start > 0:
        _fixed(h, m, n, x)              # the slacks of the general rows at the fixed values
        gx = np.empty(m)
        _gx(indptr, indices, data, x, gx)
        for i in range(m + 2 * n):
            if i < m:
                s = h[i] - gx[i]
            elif i < m + n:
                s = h[i] - x[i - m]
            else:
                s = h[i] + x[i - m - n]
            z[i] = max(s, margin) if h[i] < 1e300 else 1.0
            lam[i] = 1.0 if start == 1 else max(lam[i], margin)
    rows, nnz = 0, 0
    for i in range(m):
        if h[i] < 1e300:
            rows += 1
            nnz += indptr[i + 1] - indptr[i]
    cp = np.empty(rows + 1, dtype=np.int64)
    ci = np.empty(nnz, dtype=np.int64)
    cd = np.empty(nnz)
    mt = rows + 2 * n
    ch, cz, cl = np.empty(mt), np.empty(mt), np.empty(mt)
    cp[0] = 0
    r, e = 0, 0
    for i in range(m):
        if h[i] < 1e300:
            for a in range(indptr[i], indptr[i + 1]):
                ci[e], cd[e] = indices[a], data[a]
                e += 1
            ch[r], cz[r], cl[r] = h[i], z[i], lam[i]
            r += 1
            cp[r] = e
    for i in range(2 * n):
        ch[rows + i], cz[rows + i], cl[rows + i] = h[m + i], z[m + i], lam[m + i]
    it, status = _ipm_core(cp, ci, cd, pdiag, q, ch, x, cz, cl, kd, tol, max_iter, reg)
    r = 0
    for i in range(m):
        if h[i] < 1e300:
            z[i], lam[i] = cz[r], cl[r]
            r += 1
        else:
            z[i], lam[i] = 1.0, 0.0
    for i in range(2 * n):
        z[m + i], lam[m + i] = cz[rows + i], cl[rows + i]
    return it, status


def band_width(G: sp.spmatrix) -> int:
    """Half-bandwidth ``kd`` of ``G' G``: the largest column spread of a row of ``G``."""
    G = sp.csr_matrix(G)
    kd = 0
    for i in range(G.shape[0]):
        cols = G.indices[G.indptr[i]:G.indptr[i + 1]]
        if cols.size:
            kd = max(kd, int(cols.max() - cols.min()))
    return kd


def solve_banded_qp(G, pdiag, q, h, lo=None, hi=None, x0=None, tol: float = 1e-9,
                    max_iter: int = 60, reg: float = 1e-10):
    """Solve ``min 1/2 x' diag(pdiag) x + q' x  s.t.  G x <= h, lo <= x <= hi`` (banded IPM).

    Parameters
    ----------
    G : scipy.sparse matrix (m, n)
        Constraint matrix; its rows should couple nearby columns (small :func:`band_width`).
    pdiag : array_like (n,)
        Diagonal of the (positive semi-definite) Hessian.
    q, h : array_like
        Linear cost (n,) and right-hand side (m,); ``h_i = +inf`` drops row i for this solve.
    lo, hi : array_like (n,), optional
        Variable bounds (default unbounded; infinite entries are absent).
    x0 : array_like (n,), optional
        Primal starting point (default 0); slacks start at ``max(h - G x0, 1)``.
    tol : float
        Tolerance on the scaled residuals and the complementarity ``z' lam / m``.
    max_iter : int
    reg : float
        Diagonal regularisation of the Newton matrix.

    Returns
    -------
    x : numpy.ndarray
    iterations : int
    status : str
        ``"optimal"`` or one of :data:`STATUS`.
    """
    G = sp.csr_matrix(G, dtype=float)
    G.sort_indices()
    m, n = G.shape
    h = np.asarray(h, dtype=float)
    if h.shape != (m,) or np.size(q) != n or np.size(pdiag) != n:
        raise SchedulerError(f"solve_banded_qp: shapes G {G.shape}, q {np.shape(q)}, "
                             f"h {h.shape}, pdiag {np.shape(pdiag)} do not match")
    lo = np.full(n, -np.inf) if lo is None else np.asarray(lo, dtype=float)
    hi = np.full(n, np.inf) if hi is None else np.asarray(hi, dtype=float)
    for name, arr in (("h", h), ("bounds", np.r_[hi, -lo])):
        if np.any(np.isnan(arr)) or np.any(arr == -np.inf):
            raise SchedulerError(f"solve_banded_qp: {name} must be finite or +inf (absent)")
    hb = np.r_[h, hi, -lo]
    x = np.zeros(n) if x0 is None else np.array(x0, dtype=float)
    z, lam = np.empty(hb.size), np.empty(hb.size)
    it, st = _call(G.indptr.astype(np.int64), G.indices.astype(np.int64), G.data,
                   np.asarray(pdiag, dtype=float), np.asarray(q, dtype=float), hb, x, z, lam,
                   band_width(G), tol, max_iter, reg, 1.0, 1)
    return x, it, STATUS[st]


_compiled = False


def _call(*args):
    """:func:`_ipm`; the first call (compilation or a cache load) with numba's warnings off."""
    global _compiled
    if _compiled:
        return _ipm(*args)
    with warnings.catch_warnings():
        # numba reports an unwritable cache directory as a warning; the solve is unaffected
        warnings.simplefilter("ignore")
        out = _ipm(*args)
    _compiled = True
    return out


class IpmBackend:
    """:func:`solve_banded_qp`'s interior point on a :class:`~..transcription.Transcription`.

    Each side of ``l <= A x <= u`` that an update may make finite (``Transcription.lo_used``,
    ``hi_used``) becomes a row of ``G x <= h`` (a side that is ``+-inf`` in an update, such as a
    dropped upper line of the aerodynamic power, is absent for that solve); the variable bounds
    are kept apart (diagonal terms of the Newton matrix, absent where infinite). Variables are
    reordered step by step, which makes the Newton matrix banded. Warm start: the previous
    solution shifted by one step, slacks and multipliers at least ``warm_margin`` inside.

    Parameters
    ----------
    tr : Transcription
    tol : float
        Interior-point tolerance (default 1e-9).
    max_iter : int
    warm_start : bool
    warm_margin : float
    """

    def __init__(self, tr, tol: float = 1e-9, max_iter: int = 60, warm_start: bool = True,
                 warm_margin: float = 1e-2):
        if sp.triu(tr.P, 1).nnz:
            raise SchedulerError("IpmBackend needs a diagonal Hessian")
        self.tr, self.tol, self.max_iter = tr, float(tol), int(max_iter)
        self.warm, self.margin = bool(warm_start), float(warm_margin)
        n = tr.n_var
        order = np.empty(n, dtype=np.int64)
        nb = len(tr.blocks)
        for i, idx in enumerate(tr.blocks.values()):
            order[np.arange(tr.n) * nb + i] = idx
        self.order = order                          # new position -> transcription index
        A = tr.A.tocsr()[:, order]
        self._up = np.flatnonzero(tr.hi_used)
        self._dn = np.flatnonzero(tr.lo_used)
        G = sp.vstack([A[self._up], -A[self._dn]], format="csr")
        G.sort_indices()
        self.G = G
        self._ip, self._ix = G.indptr.astype(np.int64), G.indices.astype(np.int64)
        self.kd = band_width(G)
        self._pdiag = np.asarray(tr.P.diagonal(), dtype=float)[order]
        # the warm start's shift, as source positions: variables (and their bounds) one step
        # later, the last step held; row multipliers by kind (Transcription.shifted_dual)
        xsrc = np.arange(n)
        xsrc[:-nb] = xsrc[nb:]
        self._xsrc = xsrc
        rsrc = np.rint(tr.shifted_dual(np.arange(tr.A.shape[0], dtype=float))).astype(np.int64)
        pos = []
        for k0, idx in ((0, self._up), (self._up.size, self._dn)):
            where = np.full(tr.A.shape[0], -1, dtype=np.int64)
            where[idx] = k0 + np.arange(idx.size)
            src = where[rsrc[idx]]
            pos.append(np.where(src >= 0, src, k0 + np.arange(idx.size)))
        m = G.shape[0]
        self._lsrc = np.concatenate(pos + [m + xsrc, m + n + xsrc])
        self._prev = None
        self.iterations = 0

    def reset(self) -> None:
        """Drop the warm start."""
        self._prev = None

    def _rhs(self) -> np.ndarray:
        tr, o = self.tr, self.order
        return np.concatenate((tr.row_hi[self._up], -tr.row_lo[self._dn], tr.col_hi[o],
                               -tr.col_lo[o]))

    def solve(self, same_step: bool = False):
        """Solve with the transcription's current data; returns ``(x, status, objective)``.

        ``same_step``: start from the previous solution as it is, not shifted (another problem
        of the same instant, such as the next stop pattern of :mod:`..stop_planning`; cold when
        there is none), whatever ``warm_start`` says."""
        tr = self.tr
        h = self._rhs()
        q = tr.q[self.order]
        if same_step and self._prev is not None:
            xp, lp = self._prev
            x, lam, start = xp.copy(), lp.copy(), 2
        elif self.warm and not same_step and self._prev is not None:
            xp, lp = self._prev
            x, lam, start = xp[self._xsrc], lp[self._lsrc], 2
        else:
            x, lam, start = np.zeros(tr.n_var), np.empty(h.size), 1
        z = np.empty(h.size)
        it, st = _call(self._ip, self._ix, self.G.data, self._pdiag, q, h, x, z, lam, self.kd,
                       self.tol, self.max_iter, 1e-10, self.margin if start == 2 else 1.0,
                       start)
        self.iterations = int(it)
        if st != 0 and same_step and start == 2:
            # a start from a neighbouring problem's solution that did not converge: cold
            self._prev = None
            out = self.solve(same_step=True)
            self.iterations += int(it)
            return out
        out = np.empty_like(x)
        out[self.order] = x
        if st != 0:
            self._prev = None
            return out, f"IPM: {STATUS[st]} after {it} iterations", float("nan")
        self._prev = (x, lam)
        return out, "optimal", float(0.5 * np.dot(self._pdiag * x, x) + np.dot(q, x)
                                     + tr.const)
