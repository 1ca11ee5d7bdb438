"""The ramp-down reserve with an imperfect forecast: the band from the forecast's measured
running-mean error, and no trips with persistence and noisy forecasts."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swse_opt.scheduling import ConvexScheduler, GreedyScheduler
from swse_opt.scheduling.safety import ReserveBand
from swse_opt.studies.hydrogen import noisy_forecast
from swse_opt.wind import stochastic_wind


def _batch_band(v, fc, n):
    """Independent batch computation: per lead j the running-mean errors m_j(t) of every
    forecast t, regressed (least squares) on the wind's deviation from its mean so far at t;
    the residual spread at the 95 % upper confidence limit with n_eff = n (1 - rho)/(1 + rho)."""
    from scipy.stats import chi2

    dev = v - np.cumsum(v) / np.arange(1, v.size + 1)
    out = np.zeros(n)
    for j in range(1, n):
        t = np.arange(v.size - j)
        m = np.array([np.mean(v[k:k + j + 1] - fc[k][:j + 1]) for k in t])
        X = np.c_[np.ones(t.size), dev[t]]
        coef, *_ = np.linalg.lstsq(X, m, rcond=None)
        r = m - X @ coef
        c = m - m.mean()
        rho = min(max(np.dot(c[1:], c[:-1]) / (t.size - 1) / np.var(m), 0.0), 0.999)
        n_eff = t.size * (1 - rho) / (1 + rho)
        out[j] = np.sqrt(np.mean(r ** 2)) * np.sqrt(n_eff / chi2.ppf(0.05, n_eff))
    return out


def test_band_of_persistence_is_the_measured_running_mean_drop_given_the_deviation():
    v = np.asarray(stochastic_wind(1500.0, mean_mps=10.0, seed=5).at(np.arange(1500)),
                   dtype=float)
    n = 12
    band = ReserveBand(n, 1.0, z=3.0, min_samples=10)
    for x in v:
        band.observe(x)                        # default: persistence, v held
    assert np.all(band.effective_samples()[1:] >= 10)   # measured at every lead
    expect = _batch_band(v, [np.full(n, x) for x in v], n)
    np.testing.assert_allclose(band.spread(10.0)[1:], expect[1:], rtol=2e-2)
    assert band.spread(10.0)[0] == 0.0          # lead 0: the measured wind itself
    # successive running-mean drops overlap: far fewer independent samples than forecasts
    assert band.effective_samples()[n - 1] < 0.2 * 1500
    # after a gust the persistence forecast is expected to be too high (mean reversion)
    assert np.all(band.expected_error(v.mean() + 4.0)[2:] < band.expected_error(v.mean())[2:])


def test_band_of_a_noisy_forecast_is_its_own_error_not_the_wind_drop():
    """Forecast = truth + independent N(0, (0.3 sqrt(j))^2) errors: the running-mean error's
    spread is 0.3 sqrt(sum_{i<=j} i) / (j + 1) (about 0.2 m/s), far below the persistence drop
    of the same wind; checked within the sampling error of 3000 forecasts."""
    n = 16
    v = np.asarray(stochastic_wind(3100.0, mean_mps=10.0, seed=2).at(np.arange(3000 + n)),
                   dtype=float)
    fc = noisy_forecast(v, 3000, n, seed=4)
    band, pers = ReserveBand(n, 1.0), ReserveBand(n, 1.0)
    for k in range(3000):
        band.observe(v[k], fc[k])
        pers.observe(v[k])
    j = np.arange(n)
    theory = 0.3 * np.sqrt(j * (j + 1) / 2.0) / (j + 1)
    np.testing.assert_allclose(band.spread(10.0)[1:], theory[1:], rtol=0.1)
    assert np.all(band.spread(10.0)[4:] < 0.3 * pers.spread(10.0)[4:])


def test_reserve_wind_has_the_band_as_its_running_mean_deficit():
    band = ReserveBand(10, 1.0, z=2.5, min_samples=5)
    rng = np.random.default_rng(0)
    for x in 9.0 + rng.standard_normal(50):
        band.observe(x)
    f = np.linspace(9.0, 11.0, 10)
    w = band.winds(f, 10.0)
    deficit = np.cumsum(f - w) / np.arange(1, 11)
    assert np.all(deficit >= 2.5 * band.spread(10.0) - 1e-12)
    assert np.all(f - w >= -1e-12)                      # never above the forecast
    # before any data the prior (persistence drop, class A) averaged over the leads: its
    # reserve wind is the forecast less z times the pointwise prior drop
    fresh = ReserveBand(10, 1.0, z=2.0)
    pointwise = np.diff(fresh.spread(10.0) * np.arange(1, 11), prepend=0.0)
    np.testing.assert_allclose(f - fresh.winds(f, 10.0), 2.0 * pointwise, atol=1e-12)
    assert np.array_equal(ReserveBand(10, 1.0, z=0.0).winds(f, 10.0), f)   # perfect: as is


def _lull_wind(seed, mean, n=120, depth=0.5, at=70):
    v = stochastic_wind(float(n + 1), mean_mps=mean, seed=seed).at(np.arange(n))
    dip = 1.0 - depth * np.exp(-0.5 * ((np.arange(n) - at) / 6.0) ** 2)
    return np.asarray(v * dip, dtype=float)


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000), mean=st.floats(7.0, 12.0), depth=st.floats(0.3, 0.7),
       noisy=st.booleans())
def test_no_trips_with_persistence_or_noisy_forecasts_on_winds_with_lulls(params, seed, mean,
                                                                         depth, noisy):
    """Imperfect forecast: a lull the forecast does not see (persistence) or sees with an error
    (noisy) never leaves a trip: every stop is from the shut-down allowance (or in danger,
    none here), and the rotor never dips below omega_B."""
    v = _lull_wind(seed, mean, depth=depth)
    vx = np.r_[v, np.full(400, v[-1])]
    for s in (GreedyScheduler(params), ConvexScheduler(params, horizon_s=20.0)):
        f = noisy_forecast(vx, v.size, s.forecast_steps, seed=seed) if noisy else "persistence"
        t = s.run(v, forecast=f, bound=False).totals
        assert t.trips == 0 and t.ramp_violations == 0 and t.range_violations == 0, s.name
        assert t.balance_violations == 0, s.name


@pytest.mark.slow
@settings(max_examples=2, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000), mean=st.floats(7.0, 12.0), depth=st.floats(0.3, 0.7))
def test_nmpc_does_not_trip_with_persistence_or_noisy_forecasts(params, seed, mean, depth):
    from swse_opt.scheduling.nmpc import NMPCScheduler

    v = _lull_wind(seed, mean, depth=depth)
    vx = np.r_[v, np.full(400, v[-1])]
    for noisy in (False, True):
        s = NMPCScheduler(params, horizon_s=10.0)
        f = noisy_forecast(vx, v.size, s.forecast_steps, seed=seed) if noisy else "persistence"
        t = s.run(v, forecast=f, bound=False).totals
        assert t.trips == 0 and t.balance_violations == 0, noisy


def test_central_forecast_reverts_a_held_dip_and_leaves_a_perfect_forecast_alone():
    """The preferences' central forecast: persistence of a dip rises towards the mean by the
    measured expected error (its running mean over the leads *is* that error); z = 0 (perfect
    forecast) returns the forecast untouched."""
    v = np.asarray(stochastic_wind(900.0, mean_mps=9.0, seed=3).at(np.arange(900)), dtype=float)
    band = ReserveBand(20, 1.0, z=3.0)
    for x in v:
        band.observe(x)
    dip = v.mean() - 3.0
    f = np.full(30, dip)
    c = band.central(f, dip)
    E = band.expected_error(dip)
    np.testing.assert_allclose(np.cumsum(c[:20] - f[:20]) / np.arange(1, 21), E, atol=1e-12)
    assert np.all(E[3:] > 0.0) and np.all(c[20:] == c[19])   # rises; last lead held
    perfect = ReserveBand(20, 1.0, z=0.0)
    assert perfect.central(f, dip) is not None and np.array_equal(perfect.central(f, dip), f)


def test_a_long_band_measures_only_the_first_leads():
    """At a 1-ms step the reserve looks 78 000 steps ahead: the error is measured at the first
    MAX_MEASURED_LEADS leads (no n x n store), the rest keeps the a-priori spread."""
    from swse_opt.scheduling.safety import MAX_MEASURED_LEADS

    band = ReserveBand(78_002, 0.001, z=3.0)
    for x in np.linspace(10.0, 9.0, 50):
        band.observe(x)
    w = band.winds(np.full(10, 10.0), 9.0)
    assert w.shape == (78_002,) and band._fc.shape == (MAX_MEASURED_LEADS, MAX_MEASURED_LEADS)
    assert np.all(np.isfinite(w)) and np.all(w <= 10.0)
