"""Tests of swse_opt.wind: series validation, profiles, Weibull, Kaimal synthesis, CSV import."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, signal

from swse_opt.errors import WindDataError
from swse_opt.wind import (
    WindSeries,
    constant_wind,
    kaimal_spectrum,
    load_wind_csv,
    ntm_sigma,
    ramp_wind,
    sample_weibull_mean,
    step_wind,
    stochastic_wind,
    weibull_scale_for_mean,
)

V_HUB, Z_HUB = 10.5, 80.0


@pytest.fixture(scope="module")
def long_record():
    """2 h at 0.1 s, class A, 10.5 m/s (the paper's mean speed)."""
    return stochastic_wind(7200.0, dt_s=0.1, mean_mps=V_HUB, hub_height_m=Z_HUB, seed=3)


# --- Kaimal spectrum and NTM -------------------------------------------------------------------

@pytest.mark.parametrize(("sigma", "v_hub", "z"), [(2.0, 10.5, 80.0), (1.2, 6.0, 40.0),
                                                   (3.0, 20.0, 150.0)])
def test_kaimal_integrates_to_variance(sigma, v_hub, z):
    # substitution f = x / (1 - x) maps [0, inf) onto [0, 1)
    def integrand(x):
        return kaimal_spectrum(x / (1 - x), sigma, v_hub, z) / (1 - x) ** 2
    area_sub, _ = integrate.quad(integrand, 0.0, 1.0, limit=200)
    f = np.geomspace(1e-9, 1e5, 200_001)
    area_log = integrate.trapezoid(kaimal_spectrum(f, sigma, v_hub, z), f)
    assert area_sub == pytest.approx(sigma**2, rel=0.01)
    assert area_log == pytest.approx(sigma**2, rel=0.01)


def test_kaimal_length_scale_and_shape():
    # z <= 60 m: L = 8.1 * 0.7 z; z > 60 m: L = 8.1 * 42 m. S(0) = 4 sigma^2 L / V.
    assert kaimal_spectrum(0.0, 1.0, 10.0, 50.0) == pytest.approx(4 * 8.1 * 35.0 / 10.0)
    assert kaimal_spectrum(0.0, 1.0, 10.0, 90.0) == pytest.approx(4 * 8.1 * 42.0 / 10.0)
    f = np.array([10.0, 100.0])  # inertial subrange: slope -5/3
    s = kaimal_spectrum(f, 1.0, 10.0, 90.0)
    assert np.log(s[1] / s[0]) / np.log(10.0) == pytest.approx(-5 / 3, abs=0.01)
    with pytest.raises(WindDataError):
        kaimal_spectrum(-1.0, 1.0, 10.0, 90.0)


def test_ntm_sigma_values():
    assert ntm_sigma(10.5, "A") == pytest.approx(0.16 * (0.75 * 10.5 + 5.6))
    assert ntm_sigma(15.0, "A+") == pytest.approx(0.18 * 16.85)
    assert ntm_sigma(15.0, "B") == pytest.approx(0.14 * 16.85)
    assert ntm_sigma(15.0, "C") == pytest.approx(0.12 * 16.85)
    np.testing.assert_allclose(ntm_sigma(np.array([4.0, 8.0])), 0.16 * np.array([8.6, 11.6]))
    with pytest.raises(WindDataError, match="'D'"):
        ntm_sigma(10.0, "D")


# --- stochastic synthesis ----------------------------------------------------------------------

def test_long_record_std_matches_ntm(long_record):
    v = long_record.v_mps
    assert v.min() > 0.0  # no clipping, so v - mean is the synthesised turbulence
    sigma1 = ntm_sigma(V_HUB, "A")
    assert v.std() == pytest.approx(sigma1, rel=0.05)
    assert v.mean() == pytest.approx(V_HUB, abs=0.01)


def test_long_record_psd_follows_kaimal(long_record):
    u = long_record.v_mps - long_record.v_mps.mean()
    f, p = signal.welch(u, fs=10.0, nperseg=4096)
    s = kaimal_spectrum(f, ntm_sigma(V_HUB), V_HUB, Z_HUB)
    edges = np.geomspace(0.01, 2.0, 7)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        band = (f >= lo) & (f < hi)
        assert p[band].mean() / s[band].mean() == pytest.approx(1.0, abs=0.25), (lo, hi)
    band = (f > 0.1) & (f < 2.0)
    slope = np.polyfit(np.log(f[band]), np.log(p[band]), 1)[0]
    assert slope == pytest.approx(-5 / 3, abs=0.1)


def test_short_window_is_cut_from_longer_base():
    w30 = stochastic_wind(30.0, mean_mps=V_HUB, seed=5)
    w600 = stochastic_wind(600.0, mean_mps=V_HUB, seed=5)
    assert w30.t_s[0] == 0.0 and w30.t_s[-1] == pytest.approx(30.0)
    np.testing.assert_array_equal(w30.v_mps, w600.v_mps[: w30.t_s.size])
    # a 30 s window holds much less than sigma1 on average (energy sits below 1/30 Hz)
    stds = [stochastic_wind(30.0, dt_s=0.1, mean_mps=V_HUB, seed=s).v_mps.std() for s in range(40)]
    assert np.mean(stds) < 0.8 * ntm_sigma(V_HUB)


def test_seed_reproducibility():
    a = stochastic_wind(60.0, mean_mps=9.0, seed=11)
    b = stochastic_wind(60.0, mean_mps=9.0, seed=11)
    c = stochastic_wind(60.0, mean_mps=9.0, seed=12)
    np.testing.assert_array_equal(a.v_mps, b.v_mps)
    assert not np.allclose(a.v_mps, c.v_mps)
    wa = stochastic_wind(60.0, weibull_c=11.85, seed=11)
    wb = stochastic_wind(60.0, weibull_c=11.85, seed=11)
    np.testing.assert_array_equal(wa.v_mps, wb.v_mps)


def test_turbulence_scales_with_class():
    # same seed, same phases: the turbulence is proportional to I_ref
    ua = stochastic_wind(600.0, mean_mps=12.0, turbulence_class="A", seed=2).v_mps - 12.0
    uc = stochastic_wind(600.0, mean_mps=12.0, turbulence_class="C", seed=2).v_mps - 12.0
    np.testing.assert_allclose(uc, ua * 0.12 / 0.16, atol=1e-12)


def test_stochastic_wind_clips_at_zero():
    w = stochastic_wind(600.0, mean_mps=0.5, turbulence_class="A+", seed=0)
    assert w.v_mps.min() == 0.0


def test_stochastic_wind_needs_exactly_one_mean_source():
    with pytest.raises(WindDataError):
        stochastic_wind(10.0)
    with pytest.raises(WindDataError):
        stochastic_wind(10.0, mean_mps=10.0, weibull_c=11.0)


# --- Weibull -----------------------------------------------------------------------------------

def test_weibull_scale_for_paper_mean():
    assert weibull_scale_for_mean(10.5, 2.0) == pytest.approx(11.85, abs=0.005)
    assert weibull_scale_for_mean(10.0, 1.0) == pytest.approx(10.0)  # exponential: c = mean


def test_sampled_means_have_weibull_mean():
    k, c = 2.0, weibull_scale_for_mean(10.5, 2.0)
    rng = np.random.default_rng(1)
    draws = np.array([sample_weibull_mean(k, c, rng) for _ in range(20_000)])
    sd = c * math.sqrt(math.gamma(1 + 2 / k) - math.gamma(1 + 1 / k) ** 2)
    assert draws.mean() == pytest.approx(10.5, abs=4 * sd / math.sqrt(draws.size))
    assert draws.std() == pytest.approx(sd, rel=0.03)


def test_stochastic_wind_means_follow_weibull():
    c = weibull_scale_for_mean(10.5, 2.0)
    means = [stochastic_wind(600.0, dt_s=1.0, weibull_c=c, seed=s).v_mps.mean()
             for s in range(1500)]
    sd = c * math.sqrt(math.pi / 4 * (4 / math.pi - 1))  # Rayleigh std (k = 2)
    assert np.mean(means) == pytest.approx(10.5, abs=4 * sd / math.sqrt(len(means)) + 0.05)


# --- deterministic profiles and WindSeries -----------------------------------------------------

def test_step_wind_levels_and_times():
    w = step_wind([9.0, 11.0, 9.0], [3.0, 7.0], 10.0, dt_s=0.01)
    assert w.t_s[0] == 0.0 and w.t_s[-1] == 10.0
    np.testing.assert_allclose(w.at([0.0, 2.99, 3.0, 5.0, 6.99, 7.0, 9.0, 10.0]),
                               [9, 9, 11, 11, 11, 9, 9, 9])
    assert w.at(2.995) == pytest.approx(10.0)
    assert w.mean() == pytest.approx((3 * 9 + 4 * 11 + 3 * 9) / 10, abs=0.01)


def test_ramp_wind_levels_and_times():
    w = ramp_wind([9.0, 11.0, 9.0], [3.0, 7.0], 2.0, 12.0, dt_s=0.1)
    np.testing.assert_allclose(w.at([0.0, 3.0, 4.0, 5.0, 6.5, 7.0, 8.5, 9.0, 12.0]),
                               [9, 9, 10, 11, 11, 11, 9.5, 9, 9])
    assert np.max(np.abs(np.diff(w.v_mps) / np.diff(w.t_s))) == pytest.approx(1.0)
    with pytest.raises(WindDataError):
        ramp_wind([9.0, 11.0, 9.0], [3.0, 4.0], 2.0, 12.0)  # ramps overlap
    with pytest.raises(WindDataError):
        step_wind([9.0, 11.0], [3.0, 7.0], 10.0)  # one level too few


def test_constant_wind_and_series_methods(tmp_path):
    w = constant_wind(8.0, 20.0)
    assert w.duration_s == 20.0 and w.mean() == 8.0 and w.at(-5.0) == 8.0
    assert w.covers(20.0) and not w.covers(20.1) and not w.covers(10.0, t_start_s=-1.0)
    r = step_wind([5.0, 7.0], [1.0], 2.0, dt_s=0.5).resample(0.3)
    np.testing.assert_allclose(r.t_s, [0.0, 0.3, 0.6, 0.9, 1.2, 1.5, 1.8, 2.0])
    df = r.to_pandas()
    assert list(df.columns) == ["t_s", "v_mps"] and len(df) == 8


def test_at_interpolates_and_holds_ends():
    w = WindSeries([0.0, 1.0, 3.0], [2.0, 4.0, 0.0])
    assert w.at(0.5) == pytest.approx(3.0)
    assert w.at(2.0) == pytest.approx(2.0)
    np.testing.assert_allclose(w.at(np.array([[-1.0, 5.0]])), [[2.0, 0.0]])
    assert isinstance(w.at(1.5), float)
    with pytest.raises(ValueError, match="read-only"):
        w.v_mps[0] = 1.0


@pytest.mark.parametrize(("t", "v", "pattern"), [
    ([0.0, 1.0, 1.0], [1.0, 1.0, 1.0], r"index 2: t = 1.0 s"),
    ([0.0, 1.0, 2.0], [1.0, -0.5, 1.0], r"negative speed -0.5 m/s at index 1"),
    ([0.0, 1.0, 2.0], [1.0, 1.0, np.nan], r"non-finite speed v_mps = nan at index 2"),
    ([0.0, np.inf], [1.0, 1.0], r"non-finite time t_s = inf at index 1"),
    ([0.0], [1.0], r"at least 2 samples"),
    ([0.0, 1.0], [1.0, 1.0, 1.0], r"equal length"),
])
def test_series_validation_names_index(t, v, pattern):
    with pytest.raises(WindDataError, match=pattern):
        WindSeries(t, v)


# --- CSV ---------------------------------------------------------------------------------------

def _write(tmp_path, text, name="wind.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_csv_round_trip_is_exact(tmp_path):
    w = stochastic_wind(20.0, dt_s=0.05, mean_mps=V_HUB, seed=4)
    back = load_wind_csv(w.to_csv(tmp_path / "gust.csv"))
    np.testing.assert_array_equal(back.t_s, w.t_s)
    np.testing.assert_array_equal(back.v_mps, w.v_mps)
    assert back.name == "gust"


def test_csv_extra_columns_and_blank_lines(tmp_path):
    p = _write(tmp_path, "note, v_mps ,t_s\nx,5,0\n\ny,6,1.5\n")
    w = load_wind_csv(p)
    np.testing.assert_array_equal(w.t_s, [0.0, 1.5])
    np.testing.assert_array_equal(w.v_mps, [5.0, 6.0])


@pytest.mark.parametrize(("text", "pattern"), [
    ("", r"bad\.csv: empty file"),
    ("t_s,v_mps\n", r"bad\.csv: needs at least 2 data rows, found 0"),
    ("t_s,speed\n0,1\n1,2\n",
     r"bad\.csv: missing column 'v_mps'; found columns \['t_s', 'speed'\]"),
    ("time,v_mps\n0,1\n1,2\n", r"missing column 't_s'"),
    ("t_s,v_mps\n0,1\n1,nan\n", r"bad\.csv: line 3 \(data row 2\): column 'v_mps': 'nan'"),
    ("t_s,v_mps\n0,1\n1,abc\n2,3\n", r"line 3 \(data row 2\): column 'v_mps': 'abc' is not"),
    ("t_s,v_mps\n0,1\nx,2\n", r"line 3 \(data row 2\): column 't_s': 'x'"),
    ("t_s,v_mps\n0,1\n1\n", r"line 3 \(data row 2\): column 'v_mps': ''"),
    ("t_s,v_mps\n0,1\n1,2\n2,-0.1\n", r"line 4 \(data row 3\): negative speed v_mps = -0.1"),
    ("t_s,v_mps\n0,1\n1,2\n1,3\n", r"line 4 \(data row 3\): time t_s = 1.0 s not after 1.0 s"),
    ("t_s,v_mps\n0,1\n\n2,2\n1,3\n", r"line 5 \(data row 3\): time t_s = 1.0 s not after 2.0"),
])
def test_csv_errors_name_row_or_column(tmp_path, text, pattern):
    with pytest.raises(WindDataError, match=pattern):
        load_wind_csv(_write(tmp_path, text, "bad.csv"))


def test_csv_missing_file_is_wind_data_error(tmp_path):
    with pytest.raises(WindDataError, match="nope.csv"):
        load_wind_csv(tmp_path / "nope.csv")


# --- properties --------------------------------------------------------------------------------

@st.composite
def valid_series(draw):
    n = draw(st.integers(2, 40))
    steps = draw(st.lists(st.floats(1e-3, 1e3), min_size=n - 1, max_size=n - 1))
    t0 = draw(st.floats(-1e3, 1e3))
    v = draw(st.lists(st.floats(0.0, 60.0), min_size=n, max_size=n))
    return t0 + np.concatenate([[0.0], np.cumsum(steps)]), np.array(v)


@settings(max_examples=200, deadline=None)
@given(valid_series(), st.lists(st.floats(-1e4, 1e4), min_size=1, max_size=20))
def test_valid_series_constructs_and_at_stays_in_range(series, query):
    t, v = series
    w = WindSeries(t, v)
    out = w.at(np.array(query))
    assert np.all(out >= v.min()) and np.all(out <= v.max())
    np.testing.assert_allclose(w.at(t), v)
    assert v.min() - 1e-9 <= w.mean() <= v.max() + 1e-9


@settings(max_examples=50, deadline=None)
@given(valid_series())
def test_csv_round_trip_property(tmp_path_factory, series):
    w = WindSeries(*series)
    back = load_wind_csv(w.to_csv(tmp_path_factory.mktemp("rt") / "w.csv"))
    np.testing.assert_array_equal(back.t_s, w.t_s)
    np.testing.assert_array_equal(back.v_mps, w.v_mps)
