"""Sparse standard form of a :class:`~.problem.SchedulingProblem` over a horizon.

:class:`Transcription` turns the declaration of :mod:`.problem` into
``minimise 1/2 x' P x + q' x  s.t.  l <= A x <= u``, variable bounds and integrality, built once
and updated in place per solve (bounds and linear costs only); :class:`Plan` is a solution split
by block. Solvers live in :mod:`.convex` (OSQP direct, the cvxpy peer) and :mod:`.milp` (HiGHS).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import SchedulerError
from .problem import SchedulingProblem, StageData

__all__ = ["Transcription", "Plan"]


@dataclass(frozen=True)
class Plan:
    """Solution of a transcribed problem, by block (arrays over the horizon steps 1..n).

    Attributes
    ----------
    p : numpy.ndarray
        Electrolyzer power (pu).
    eta : numpy.ndarray
        Normalised hydrogen rate (times ``h2.h_ref_kg_s`` for kg/s).
    K : numpy.ndarray or None
        Kinetic energy (pu s), storage models only.
    u, v, w : numpy.ndarray or None
        On, start, stop (on/off models only).
    s : numpy.ndarray
        Soft-constraint slack (pu s with storage, pu without).
    objective : float
        Objective value (normalised hydrogen units, minimised).
    """

    p: np.ndarray
    eta: np.ndarray
    K: np.ndarray | None
    u: np.ndarray | None
    v: np.ndarray | None
    w: np.ndarray | None
    s: np.ndarray
    objective: float


class Transcription:
    """Sparse standard form of a :class:`SchedulingProblem` over ``n`` steps.

    ``minimise 1/2 x' P x + q' x  s.t.  row_lo <= A x <= row_hi,  col_lo <= x <= col_hi``, with
    ``integrality`` (1 for the on/start/stop binaries of ``on_off="binary"``). The matrices are
    fixed; :meth:`update` rewrites only ``q``, ``row_lo/row_hi`` and ``col_lo/col_hi`` from the
    measured state and the forecast.

    Variables (blocks of length n, in this order): ``p``, ``eta`` (normalised hydrogen rate),
    ``K`` (storage), ``u, v, w`` (on/off modes), ``s`` (slack).
    """

    def __init__(self, problem: SchedulingProblem, n: int):
        if n < 1:
            raise SchedulerError(f"horizon must have at least 1 step, got {n}")
        self.problem, self.n = problem, int(n)
        pr, lim = problem, problem.limits
        onoff = pr.on_off != "none"
        quad = pr.h2_model == "quadratic"
        lines = pr.storage and pr.aero_slopes.size > 1
        names = ["p"] + ([] if quad else ["eta"]) + (["K"] if pr.storage else [])
        names += ["u", "v", "w"] if onoff else []
        names.append("s")
        self.blocks = {nm: np.arange(i * n, (i + 1) * n) for i, nm in enumerate(names)}
        self.n_var = len(names) * n
        B = self.blocks
        rows, cols, vals, lo, hi = [], [], [], [], []
        self._rows = {}

        def add(kind, entries, l, h):
            r0 = len(lo)
            for k_row, (cc, vv) in enumerate(entries):
                rows.extend([r0 + k_row] * len(cc))
                cols.extend(cc)
                vals.extend(vv)
            lo.extend(np.broadcast_to(l, len(entries)).tolist())
            hi.extend(np.broadcast_to(h, len(entries)).tolist())
            self._rows[kind] = np.arange(r0, len(lo))

        r, dt, k_ = lim.ramp_step_pu, lim.dt_s, np.arange(n)
        p, eta = B["p"], B.get("eta")
        inf = np.inf
        if not onoff:
            add("ramp0", [([p[0]], [1.0])], 0.0, 0.0)
            add("ramp", [([p[k], p[k - 1]], [1.0, -1.0]) for k in range(1, n)], -r, r)
        else:
            u, v, w = B["u"], B["v"], B["w"]
            up = [([p[0], v[0]], [1.0, -lim.startup_pu])]
            up += [([p[k], p[k - 1], u[k - 1], v[k]], [1.0, -1.0, -r, -lim.startup_pu])
                   for k in range(1, n)]
            add("up", up, -inf, 0.0)
            dn = [([p[0], u[0], w[0]], [-1.0, -r, -lim.shutdown_pu])]
            dn += [([p[k - 1], p[k], u[k], w[k]], [1.0, -1.0, -r, -lim.shutdown_pu])
                   for k in range(1, n)]
            add("down", dn, -inf, 0.0)
            add("pmax", [([p[k], u[k]], [1.0, -lim.p_max_pu]) for k in k_], -inf, 0.0)
            add("pmin", [([p[k], u[k]], [1.0, -lim.p_min_pu]) for k in k_], 0.0, inf)
            logic = [([u[0], v[0], w[0]], [1.0, -1.0, 1.0])]
            logic += [([u[k], u[k - 1], v[k], w[k]], [1.0, -1.0, -1.0, 1.0]) for k in range(1, n)]
            add("logic", logic, 0.0, 0.0)
            add("vw", [([v[k], w[k]], [1.0, 1.0]) for k in k_], -inf, 1.0)
            # valid for binaries, tightening the relaxation: start only from off, stop only
            # from on (no simultaneous half start / half stop buying ramp allowance)
            add("v_on", [([v[k], u[k]], [1.0, -1.0]) for k in k_], -inf, 0.0)
            add("w_off", [([w[k], u[k]], [1.0, 1.0]) for k in k_], -inf, 1.0)
            add("v_prev", [([v[0]], [1.0])] + [([v[k], u[k - 1]], [1.0, 1.0])
                                                for k in range(1, n)], -inf, 1.0)
            add("w_prev", [([w[0]], [1.0])] + [([w[k], u[k - 1]], [1.0, -1.0])
                                                for k in range(1, n)], -inf, 0.0)
            if pr.min_up_steps > 1:
                add("minup", [(list(v[max(0, k - pr.min_up_steps + 1):k + 1]) + [u[k]],
                               [1.0] * (k + 1 - max(0, k - pr.min_up_steps + 1)) + [-1.0])
                              for k in k_], -inf, 0.0)
            if pr.min_down_steps > 1:
                add("mindown", [(list(w[max(0, k - pr.min_down_steps + 1):k + 1]) + [u[k]],
                                 [1.0] * (k + 1 - max(0, k - pr.min_down_steps + 1)) + [1.0])
                                for k in k_], -inf, 1.0)
        h2 = pr.h2
        if quad:
            pass
        elif onoff:
            ent = [([eta[k], p[k], B["u"][k]], [1.0, -a, -b]) for k in k_
                   for a, b in zip(h2.slope, h2.icpt, strict=True)]
            add("h2", ent, -inf, 0.0)
        else:
            ent = [([eta[k], p[k]], [1.0, -a]) for k in k_ for a in h2.origin_slope]
            add("h2", ent, -inf, np.tile(h2.origin_icpt, n))
        s = B["s"]
        if pr.storage:
            K = B["K"]
            # K_k <= K_{k-1} + dt (a_k - g1 p_k - g0 u_k), a_k the net aerodynamic power; with
            # upper lines a_k <= sigma_j K_{k-1} + b_j(v_k) substituted, one row per line
            # (step-major): K_k - (1 + dt sigma_j) K_{k-1} + dt g1 p_k (+ dt g0 u_k) <= rhs
            sig = pr.aero_slopes if lines else np.zeros(1)
            dyn = []
            for k in k_:
                for sg in sig:
                    cc, vv = [K[k], p[k]], [1.0, dt * pr.g1]
                    if k > 0:
                        cc.append(K[k - 1])
                        vv.append(-(1.0 + dt * sg))
                    if onoff:
                        cc.append(B["u"][k])
                        vv.append(dt * pr.g0)
                    dyn.append((cc, vv))
            add("dyn", dyn, -inf, 0.0)
            add("soft", [([K[k], s[k]], [1.0, 1.0]) for k in k_],
                min(pr.K_min + pr.ke_reserve, pr.K_max), inf)
        else:
            add("soft", [([p[k], s[k]], [1.0, -1.0]) for k in k_], -inf, 0.0)
        # the last power under the bound of a storage-free tail (two-fidelity horizon; inf else)
        add("term", [([p[n - 1]], [1.0])], -inf, inf)
        self.A = sp.csc_matrix((vals, (rows, cols)), shape=(len(lo), self.n_var))
        self.row_lo, self.row_hi = np.array(lo, float), np.array(hi, float)
        # sides that update() may make finite (solvers that drop absent sides keep these)
        self.lo_used, self.hi_used = np.isfinite(self.row_lo), np.isfinite(self.row_hi)
        self.hi_used[self._rows["term"]] = True
        self.col_lo, self.col_hi = np.zeros(self.n_var), np.full(self.n_var, inf)
        self.col_hi[p] = lim.p_max_pu
        if pr.storage:
            self.col_hi[B["K"]] = pr.K_max
        self.integrality = np.zeros(self.n_var, dtype=int)
        if onoff:
            for nm in ("u", "v", "w"):
                self.col_hi[B[nm]] = 1.0
                if pr.on_off == "binary":
                    self.integrality[B[nm]] = 1
        self.q = np.zeros(self.n_var)
        diag = np.zeros(self.n_var)
        if quad:
            alpha, beta = pr.h2_quad
            self.q[p] = -dt * alpha
            diag[p] = dt * beta
        else:
            self.q[eta] = -dt
        if onoff:
            self.q[B["v"]] = pr.start_cost
        self.q[s] = pr.slack_penalty * (1.0 if pr.storage else dt)
        diag[s] = pr.slack_quadratic * (1.0 if pr.storage else dt)
        if pr.storage and pr.ke_weight > 0:
            diag[B["K"]] = pr.ke_weight * dt
        if pr.pitch_weight > 0:
            # pitch_cost sum_k c_k (problem module docstring), telescoped: the curtailed energy
            # falls with every unit converted (p, u) and with the energy stored at the end (K_n)
            cw = pr.pitch_cost
            self.q[p] -= cw * dt * pr.g1
            if pr.storage:
                self.q[B["K"][-1]] -= cw
                if onoff:
                    self.q[B["u"]] -= cw * dt * pr.g0
        self.P = sp.diags(diag, format="csc")
        self.const = 0.0
        self._col_lo0, self._col_hi0 = self.col_lo.copy(), self.col_hi.copy()
        self._row_lo0, self._row_hi0 = self.row_lo.copy(), self.row_hi.copy()
        self._data, self._v = None, None

    @property
    def is_qp(self) -> bool:
        """Whether the objective has a quadratic term."""
        return self.P.nnz > 0 and float(abs(self.P).max()) > 0.0

    def update(self, p0: float, on0: bool, omega0: float, v_mps, steps_on0: int = 10 ** 9,
               steps_off0: int = 10 ** 9, v_tail=None) -> StageData:
        """Write the measured state and the forecast into bounds and costs (in place).

        Arguments as :meth:`SchedulingProblem.stage_data`, which computes the data; returns it.
        """
        pr, B, R = self.problem, self.blocks, self._rows
        self._v = np.asarray(v_mps, dtype=float)[:self.n]
        d = pr.stage_data(p0, on0, omega0, self._v, steps_on0, steps_off0, v_tail)
        self.row_hi[R["term"][0]] = d.term_hi
        self.col_lo[:], self.col_hi[:] = self._col_lo0, self._col_hi0
        if pr.on_off == "none":
            ramp = R["ramp"]                         # as built (fix_pattern may drop some)
            self.row_lo[ramp], self.row_hi[ramp] = self._row_lo0[ramp], self._row_hi0[ramp]
            i = R["ramp0"][0]
            self.row_lo[i], self.row_hi[i] = d.first_lo, d.first_hi
        else:
            self.row_hi[R["up"][0]] = d.up0_rhs
            self.row_hi[R["down"][0]] = d.down0_rhs
            self.row_lo[R["logic"][0]] = self.row_hi[R["logic"][0]] = float(d.on0)
            self.row_hi[R["v_prev"][0]] = 1.0 - float(d.on0)
            self.row_hi[R["w_prev"][0]] = float(d.on0)
            self.col_lo[B["u"][:d.n_force_on]] = 1.0
            self.col_hi[B["u"][:d.n_force_off]] = 0.0
        if pr.storage:
            if pr.aero_slopes.size > 1:
                dt = pr.limits.dt_s
                rhs = dt * d.dyn_rhs.reshape(self.n, -1)      # dt (b_j(v_k) + [k=0] sigma_j K0)
                rhs[0] += d.K0
                if pr.on_off == "none":
                    rhs -= dt * pr.g0 * d.u_bar[:, None]
                self.row_hi[R["dyn"]] = rhs.ravel()
            else:
                self.row_hi[R["dyn"]] = d.dyn_rhs
            if pr.ke_weight > 0:
                dt = pr.limits.dt_s
                self.q[B["K"]] = -pr.ke_weight * dt * d.k_star - dt * d.k_lin
                if pr.pitch_weight > 0:
                    self.q[B["K"][-1]] -= pr.pitch_cost     # the pitch term of __init__
                self.const = dt * (0.5 * pr.ke_weight * float(np.sum(d.k_star ** 2))
                                   + float(np.dot(d.k_lin, d.k_star)))
        else:
            self.row_hi[R["soft"]] = d.avail
        if pr.pitch_weight > 0:
            self.const = (self.const if pr.storage and pr.ke_weight > 0 else 0.0) + d.pitch_const
        self._data = d
        return d

    def bounds(self) -> tuple:
        """Copies of ``(col_lo, col_hi, row_lo, row_hi)``: what :meth:`fix_pattern` changes."""
        return (self.col_lo.copy(), self.col_hi.copy(), self.row_lo.copy(), self.row_hi.copy())

    def set_bounds(self, bounds: tuple) -> None:
        """Restore bounds saved by :meth:`bounds` after the same :meth:`update` (in place): the
        relaxed problem again, for the next pattern, without recomputing the update."""
        for dst, src in zip((self.col_lo, self.col_hi, self.row_lo, self.row_hi), bounds,
                            strict=True):
            dst[:] = src

    def fix_pattern(self, on, free=None) -> None:
        """Fix the on/off pattern of the last :meth:`update` (in place; ``on_off="none"``).

        ``on`` (bool, one per step): on steps get ``P_min <= p``, off steps ``p = 0``; the
        last step before a stop is capped at the shut-down allowance SD and the first after
        the off steps at the start-up allowance SU, and the ramp rows across both transitions
        are dropped (the stop from SD and the start at SU are the allowances' jumps). Steps
        where ``free`` (bool, optional) is true keep the relaxed form (p in [0, P_max], the
        ``u_bar`` estimate): after an off time the stack may stay off or start. The DFIG
        constant of the energy rows follows the pattern instead of the estimate ``u_bar``, and
        the kinetic energy loses its lower bound 0 (the soft floor ``K_min`` stays: a pattern
        the rotor cannot carry costs slack instead of being infeasible). The caller keeps the
        pattern consistent with the measured state (a stop at the first step only from SD, a
        restart only after the off time). Bounds only: the matrices are unchanged, and the
        next :meth:`update` restores the relaxed problem.
        """
        pr, B, R, d = self.problem, self.blocks, self._rows, self._data
        if d is None or pr.on_off != "none":
            raise SchedulerError("fix_pattern needs a previous update() of an on_off='none' "
                                 "problem")
        on = np.asarray(on, dtype=bool)
        free = np.zeros(self.n, dtype=bool) if free is None else np.asarray(free, dtype=bool)
        if on.shape != (self.n,) or free.shape != (self.n,):
            raise SchedulerError(f"fix_pattern: pattern of {on.size} steps, horizon {self.n}")
        lim, p = pr.limits, B["p"]
        on, off = on & ~free, ~on & ~free
        self.col_lo[p[on]] = lim.p_min_pu
        self.col_hi[p[off]] = 0.0
        prev_on, prev_off = np.r_[d.on0, on[:-1]], np.r_[not d.on0, off[:-1]]
        for k in range(self.n):
            stop = off[k] and prev_on[k]
            start = prev_off[k] and not off[k]
            if start:                                    # a start: at most SU
                self.col_hi[p[k]] = min(self.col_hi[p[k]], lim.startup_pu)
            if stop and k > 0:                           # a stop: from at most SD
                self.col_hi[p[k - 1]] = min(self.col_hi[p[k - 1]], lim.shutdown_pu)
            if (stop or start) and k > 0:
                i = R["ramp"][k - 1]
                self.row_lo[i], self.row_hi[i] = -np.inf, np.inf
        if on[0] and not d.on0:
            i = R["ramp0"][0]
            self.row_lo[i], self.row_hi[i] = lim.p_min_pu, lim.startup_pu
        if pr.storage:
            # a pattern the rotor cannot carry (P_min through a calm) stays solvable: the
            # kinetic energy may go below 0, and the deficit under K_min is slack, priced as
            # every soft constraint (the relaxed problem never needs this: p may fall to 0)
            self.col_lo[B["K"]] = -np.inf
            u = np.where(free, d.u_bar, on.astype(float))
            du = pr.limits.dt_s * pr.g0 * (d.u_bar - u)
            rows = R["dyn"]
            self.row_hi[rows] = (self.row_hi[rows].reshape(self.n, -1) + du[:, None]).ravel()

    def curtailed_pu_s(self, x) -> np.ndarray:
        """Curtailed energy ``c_k`` per step (pu s) of a solution, for the last :meth:`update`.

        The quantity ``pitch_weight`` prices (problem module docstring): with storage
        ``dt a_max(v_k) - dt d(p_k) - (K_k - K_{k-1})``, without ``dt g1 (P_avail(v_k) - p_k)``.
        """
        pr, d, dt = self.problem, self._data, self.problem.limits.dt_s
        if d is None:
            raise SchedulerError("curtailed_pu_s needs a previous update()")
        x = np.asarray(x, dtype=float)
        p = x[self.blocks["p"]]
        if not pr.storage:
            return dt * pr.g1 * (d.avail - p)
        v = self._v
        K = x[self.blocks["K"]]
        u = x[self.blocks["u"]] if "u" in self.blocks else d.u_bar
        return (dt * pr.table.a_max(v) - dt * (pr.g1 * p + pr.g0 * u)
                - np.diff(np.r_[d.K0, K]))

    def unpack(self, x, objective: float = float("nan")) -> Plan:
        """Split a solution vector into a :class:`Plan`."""
        x = np.asarray(x, dtype=float)
        def g(nm):
            return x[self.blocks[nm]].copy() if nm in self.blocks else None

        eta = g("eta")
        if eta is None:
            alpha, beta = self.problem.h2_quad
            pp = g("p")
            eta = alpha * pp - 0.5 * beta * pp ** 2
        return Plan(g("p"), eta, g("K"), g("u"), g("v"), g("w"), g("s"), float(objective))

    def objective(self, x) -> float:
        """Objective value ``1/2 x'Px + q'x + const`` of a solution vector."""
        x = np.asarray(x, dtype=float)
        return float(0.5 * x @ (self.P @ x) + self.q @ x + self.const)

    def shifted(self, x) -> np.ndarray:
        """Warm start for the next step: every block moved one step earlier, last held."""
        x = np.asarray(x, dtype=float).copy()
        for idx in self.blocks.values():
            x[idx[:-1]] = x[idx[1:]]
        return x

    def shifted_dual(self, y) -> np.ndarray:
        """Row multipliers moved one step earlier (rows are grouped by kind, step-major)."""
        y = np.asarray(y, dtype=float).copy()
        for idx in self._rows.values():
            c = max(1, round(idx.size / self.n))
            if idx.size > c:
                y[idx[:-c]] = y[idx[c:]]
        return y
