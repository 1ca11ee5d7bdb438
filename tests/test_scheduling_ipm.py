"""Banded interior-point QP: against independent solvers, on the scheduling problem, failures."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from swse_opt.errors import SchedulerError
from swse_opt.scheduling import ConvexScheduler, PlantState, SchedulingProblem, Transcription
from swse_opt.scheduling.backends.cvxpy import CvxpyModel
from swse_opt.scheduling.backends.ipm import IpmBackend, band_width, solve_banded_qp
from swse_opt.scheduling.backends.osqp import OsqpBackend
from swse_opt.wind import stochastic_wind


def _random_banded_qp(seed, n=60, m=90, kd=3):
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(m):
        j = int(rng.integers(0, n - kd))
        cols = np.unique(rng.integers(j, j + kd + 1, size=3))
        r = np.zeros(n)
        r[cols] = rng.normal(size=cols.size)
        rows.append(r)
    G = sp.csr_matrix(np.array(rows))
    x_feas = rng.normal(size=n)
    h = G @ x_feas + rng.uniform(0.1, 1.0, m)           # strictly feasible at x_feas
    h[rng.random(m) < 0.1] = np.inf                      # some rows absent
    pdiag = np.where(rng.random(n) < 0.5, rng.uniform(0.1, 2.0, n), 0.0)   # partly LP
    q = rng.normal(size=n)
    lo, hi = x_feas - 2.0, x_feas + 2.0
    return G, pdiag, q, h, lo, hi


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_banded_qp_matches_clarabel(seed):
    cp = pytest.importorskip("cvxpy")
    G, pdiag, q, h, lo, hi = _random_banded_qp(seed)
    x, it, status = solve_banded_qp(G, pdiag, q, h, lo, hi)
    assert status == "optimal"
    y = cp.Variable(G.shape[1])
    fin = np.isfinite(h)
    prob = cp.Problem(cp.Minimize(0.5 * cp.sum(cp.multiply(pdiag, cp.square(y))) + q @ y),
                      [G[fin] @ y <= h[fin], y >= lo, y <= hi])
    prob.solve(solver="CLARABEL")

    def f(v):
        return 0.5 * float(np.sum(pdiag * v * v)) + float(q @ v)

    assert f(x) == pytest.approx(prob.value, rel=1e-7, abs=1e-8)
    assert np.max(G[fin] @ x - h[fin]) <= 1e-8
    assert np.all(x >= lo - 1e-9) and np.all(x <= hi + 1e-9)


@pytest.mark.parametrize("seed", [4, 5])
def test_fixed_variables_are_held_exactly(seed):
    """Equal bounds (a stop pattern's ``p = 0``): the variable is held at that value exactly and
    the rest of the solution is Clarabel's."""
    cp = pytest.importorskip("cvxpy")
    G, pdiag, q, h, lo, hi = _random_banded_qp(seed)
    fix = np.arange(3, G.shape[1], 7)
    x_feas = 0.5 * (lo + hi)
    lo[fix] = hi[fix] = x_feas[fix]
    x, it, status = solve_banded_qp(G, pdiag, q, h, lo, hi)
    assert status == "optimal"
    assert np.array_equal(x[fix], x_feas[fix])
    y = cp.Variable(G.shape[1])
    fin = np.isfinite(h)
    prob = cp.Problem(cp.Minimize(0.5 * cp.sum(cp.multiply(pdiag, cp.square(y))) + q @ y),
                      [G[fin] @ y <= h[fin], y >= lo, y <= hi])
    prob.solve(solver="CLARABEL")
    f = 0.5 * float(np.sum(pdiag * x * x)) + float(q @ x)
    assert f == pytest.approx(prob.value, rel=1e-7, abs=1e-8)


def test_band_width_is_the_row_spread():
    G = sp.csr_matrix(np.array([[1.0, 0, 0, 2.0], [0, 1.0, 1.0, 0], [0, 0, 0, 3.0]]))
    assert band_width(G) == 3
    assert band_width(sp.identity(5)) == 0


def test_bad_input_is_named():
    G = sp.identity(3, format="csr")
    with pytest.raises(SchedulerError, match="shapes"):
        solve_banded_qp(G, np.ones(3), np.ones(2), np.ones(3))
    with pytest.raises(SchedulerError, match="finite or \\+inf"):
        solve_banded_qp(G, np.ones(3), np.ones(3), np.array([1.0, -np.inf, 1.0]))
    with pytest.raises(SchedulerError, match="finite or \\+inf"):
        solve_banded_qp(G, np.ones(3), np.ones(3), np.ones(3), lo=np.array([0.0, np.nan, 0.0]))


def test_infeasible_problem_is_reported_not_raised():
    G = sp.csr_matrix(np.array([[1.0], [-1.0]]))
    x, it, status = solve_banded_qp(G, np.zeros(1), np.ones(1), np.array([-1.0, -1.0]),
                                    max_iter=40)
    assert status != "optimal"


@pytest.mark.parametrize("aero_lines", [0, 7])
def test_ipm_agrees_with_osqp_and_cvxpy_on_the_scheduling_qp(params, aero_lines):
    v = stochastic_wind(400, dt_s=1.0, mean_mps=10.0, seed=5).at(np.arange(400.0))
    pr = SchedulingProblem.from_params(params, 1.0, h2_model="quadratic",
                                       aero_lines=aero_lines, slack_penalty=50.0)
    tr = Transcription(pr, 120)
    ipm, osqp = IpmBackend(tr), OsqpBackend(tr, eps=1e-8)
    peer = CvxpyModel(pr, 120, solver="CLARABEL")
    for p0, on0, w0, k in [(0.3, True, 0.95, 0), (0.0, False, 0.8, 150), (0.7, True, 1.15, 260)]:
        d = tr.update(p0, on0, w0, v[k:k + 120])
        peer.set_data(d)
        x1, s1, f1 = ipm.solve()
        _, s2, f2 = osqp.solve()
        _, s3, f3 = peer.solve()
        assert s1 == s2 == s3 == "optimal"
        assert abs(f1 - f3) <= 1e-6 * abs(f3) and abs(f2 - f3) <= 1e-6 * abs(f3)
        ax = tr.A @ x1
        assert np.all(ax <= tr.row_hi + 1e-7) and np.all(ax >= tr.row_lo - 1e-7)


def test_warm_start_reduces_iterations(params):
    v = stochastic_wind(400, dt_s=1.0, mean_mps=9.0, seed=3).at(np.arange(400.0))
    pr = SchedulingProblem.from_params(params, 1.0, h2_model="quadratic", aero_lines=7,
                                       slack_penalty=50.0)
    its = {}
    for warm in (False, True):
        tr = Transcription(pr, 100)
        b = IpmBackend(tr, warm_start=warm)
        n = []
        for k in range(12):
            tr.update(0.4, True, 0.95, v[k:k + 100])
            assert b.solve()[1] == "optimal"
            n.append(b.iterations)
        its[warm] = np.mean(n[1:])
    assert its[True] < its[False]


def test_ipm_failure_falls_back_to_greedy_with_the_reason(params):
    s = ConvexScheduler(params, horizon_s=20.0)
    s.backend.max_iter = 1
    sp_ = s.step(PlantState(0.0, 0.95, 0.35, True, 9.5), np.full(20, 9.5))
    assert sp_.status == "fallback" and "IPM: max-iterations" in sp_.message


_SWEEP = {}


def _sweep_problem(params, n, lines):
    """One transcription, IPM and cvxpy (Clarabel) model per (horizon, lines), reused."""
    key = (n, lines)
    if key not in _SWEEP:
        pr = SchedulingProblem.from_params(params, 1.0, h2_model="quadratic", aero_lines=lines,
                                           slack_penalty=50.0)
        tr = Transcription(pr, n)
        _SWEEP[key] = (tr, IpmBackend(tr, warm_start=False),
                       CvxpyModel(pr, n, solver="CLARABEL"))
    return _SWEEP[key]


@settings(max_examples=25, derandomize=True, deadline=None)
@given(seed=st.integers(0, 10 ** 6), mean=st.floats(5.0, 14.0), tc=st.sampled_from(["A", "B", "C"]),
       n=st.sampled_from([12, 36, 60]), lines=st.sampled_from([0, 7]),
       p0=st.floats(0.0, 0.9), on0=st.booleans(), omega0=st.floats(0.75, 1.2),
       tail=st.integers(0, 40))
def test_ipm_equals_clarabel_on_random_horizons(params, seed, mean, tc, n, lines, p0, on0, omega0,
                                            tail):
    """Same objective to 1e-6 (relative) and the same first move as a second solver (Clarabel
    through cvxpy, the problem written independently) on random winds, horizons and states."""
    tr, ipm, peer = _sweep_problem(params, n, lines)
    v = stochastic_wind(n + tail + 1, dt_s=1.0, mean_mps=mean, turbulence_class=tc,
                        seed=seed).at(np.arange(n + tail + 1.0))
    peer.set_data(tr.update(p0, on0, omega0, v[:n], v_tail=v[n:n + tail] if tail else None))
    x1, s1, f1 = ipm.solve()
    x2, s2, f2 = peer.solve()
    assert (s1 == "optimal") == (s2 == "optimal")
    if s1 != "optimal":
        return
    assert abs(f1 - f2) <= 1e-6 * max(abs(f2), 1.0)
    p = tr.blocks["p"]
    assert abs(x1[p[0]] - x2[p[0]]) <= 1e-4
    ax = tr.A @ x1
    assert np.all(ax <= tr.row_hi + 1e-7) and np.all(ax >= tr.row_lo - 1e-7)
    assert np.all(x1 <= tr.col_hi + 1e-9) and np.all(x1 >= tr.col_lo - 1e-9)


def test_a_start_from_the_neighbouring_stop_pattern_gives_the_cold_optimum(params):
    """The stop planner's patterns of one instant (stop at step j, then free), each started from
    the previous pattern's solution: the objectives of cold starts, in fewer iterations."""
    t = np.arange(90.0)
    v = np.where((t >= 12) & (t < 60), 4.0, 9.5)
    pr = SchedulingProblem.from_params(params, 1.0, h2_model="quadratic", aero_lines=7,
                                       slack_penalty=50.0)
    tr = Transcription(pr, 90)
    cold, warm = IpmBackend(tr, warm_start=False), IpmBackend(tr, warm_start=False)
    its = {"cold": 0, "warm": 0}
    for j in range(4, 12):
        on = np.arange(90) < j
        free = np.arange(90) >= j + 60
        tr.update(0.2, True, 1.0, v)          # SD reachable from the fourth step on
        tr.fix_pattern(on, free)
        cold.reset()
        _, s1, f1 = cold.solve()
        _, s2, f2 = warm.solve(same_step=True)
        assert s1 == s2 == "optimal", (j, s1, s2)
        assert abs(f1 - f2) <= 1e-7 * max(abs(f1), 1.0)
        its["cold"] += cold.iterations
        its["warm"] += warm.iterations
    assert its["warm"] < its["cold"], its
