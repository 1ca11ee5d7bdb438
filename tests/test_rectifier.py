"""CS-fed multipulse rectifier: factors from ideal waveforms, harmonics, model relations."""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from jacobian_check import check_jacobian_at

from swse_opt.components import rectifier as rc
from swse_opt.params import load_params

N = 36000  # samples per period; 15 degrees = 1500 samples, switching instants between samples


def fourier_rms(w, h):
    """RMS of harmonic h of a periodic sample vector (midpoint grid over one period)."""
    return math.sqrt(2.0) * abs(np.fft.rfft(w)[h]) / len(w)


def test_constants_values():
    assert rc.K_IDC == pytest.approx(1.3505, abs=1e-4)
    assert rc.K_UAC == pytest.approx(0.8165, abs=1e-4)
    assert rc.K_UAC1 == pytest.approx(0.7797, abs=1e-4)
    assert rc.K_PAPER_EQ7 == pytest.approx(2.3391, abs=1e-4)


def test_ideal_line_voltage_is_120_degree_blocks():
    # independent construction: u_ab = +U_dc on (0, 120) deg, -U_dc on (180, 300) deg
    theta, u_ab = rc.ideal_waveforms("line_voltage", N)
    deg = np.degrees(theta)
    ref = np.where(deg < 120, 1.0, 0.0) - np.where((deg > 180) & (deg < 300), 1.0, 0.0)
    np.testing.assert_array_equal(u_ab, ref)


def test_factors_from_integrated_waveforms():
    _, i_a = rc.ideal_waveforms("line_current", N)
    _, i_dc = rc.ideal_waveforms("dc_current", N)
    _, u_ab = rc.ideal_waveforms("line_voltage", N)
    i_ac = math.sqrt(np.mean(i_a ** 2))
    assert i_ac == pytest.approx(1.0, abs=1e-9)
    # eq. (2): I_dc = 1.35 I_ac; also by trapezoid over the closed period
    i_dc_trap = np.trapezoid(np.r_[i_dc, i_dc[0]], dx=1.0 / N)
    assert abs(np.mean(i_dc) / i_ac - rc.K_IDC) < 1e-4
    assert abs(i_dc_trap / i_ac - rc.K_IDC) < 1e-4
    # eq. (3): U_ac = 0.816 U_dc (RMS of the block wave), eq. (4): fundamental 0.78 U_dc
    assert abs(math.sqrt(np.mean(u_ab ** 2)) - rc.K_UAC) < 1e-4
    assert abs(fourier_rms(u_ab, 1) - rc.K_UAC1) < 1e-4
    # 14 % peak-to-peak DC ripple: 1 - cos(30 deg) over the mean 3/pi of the six-pulse envelope
    # (Mohan, Undeland & Robbins, Power Electronics, ch. on line-frequency diode rectifiers)
    assert (i_dc.max() - i_dc.min()) / np.mean(i_dc) == pytest.approx(0.140, abs=1e-3)
    assert np.allclose(rc.dc_current(i_ac), rc.K_IDC) and rc.ac_fundamental(1.0) == rc.K_UAC1


def test_power_balance_from_waveforms():
    _, i_a = rc.ideal_waveforms("line_current", N)
    _, v_a = rc.ideal_waveforms("phase_voltage", N)
    shift = N // 3
    i_abc = [i_a, np.roll(i_a, shift), np.roll(i_a, 2 * shift)]
    v_abc = [v_a, np.roll(v_a, shift), np.roll(v_a, 2 * shift)]
    p_ac = np.mean(sum(v * i for v, i in zip(v_abc, i_abc, strict=True)))
    _, i_dc = rc.ideal_waveforms("dc_current", N)
    _, u_ab = rc.ideal_waveforms("line_voltage", N)
    i_ac = math.sqrt(np.mean(i_a ** 2))
    assert p_ac == pytest.approx(1.0 * np.mean(i_dc), rel=1e-9)  # U_dc I_dc, U_dc = 1
    # fundamental of v_a in phase with i_a (unity displacement)
    phase = np.angle(np.fft.rfft(v_a)[1]) - np.angle(np.fft.rfft(i_a)[1])
    assert abs(phase) < 1e-9
    assert math.sqrt(3) * fourier_rms(u_ab, 1) * i_ac == pytest.approx(p_ac, rel=1e-4)
    assert math.sqrt(3) * rc.K_UAC1 == pytest.approx(rc.K_IDC, rel=1e-12)


def test_six_pulse_harmonics_are_6k_pm_1_with_amplitude_1_over_h():
    _, u_ab = rc.ideal_waveforms("line_voltage", N)
    spec = np.abs(np.fft.rfft(u_ab))[:61] / np.abs(np.fft.rfft(u_ab))[1]
    chars = rc.characteristic_harmonics(6, 60)
    assert chars[:4] == [5, 7, 11, 13]
    for h in range(2, 61):
        if h in chars:
            assert spec[h] == pytest.approx(1.0 / h, rel=2e-3)
        else:
            assert spec[h] < 1e-9


def test_24_pulse_synthesis_matches_ac_voltage():
    # four bridges, secondaries 15 deg apart, primaries in series (one current), ideal
    # phase-shifting transformers = rotations of the space vector; 1/4 turns each
    _, v_a = rc.ideal_waveforms("phase_voltage", N)
    shift = N // 3
    a = np.exp(2j * np.pi / 3)
    vec0 = (2 / 3) * (v_a + a * np.roll(v_a, shift) + a * a * np.roll(v_a, 2 * shift))
    step = N // 24  # 15 degrees
    vec = sum(np.exp(1j * m * np.pi / 12) * np.roll(vec0, m * step) for m in range(4)) / 4
    u_ab = np.real(vec) - np.real(vec * np.conj(a))
    assert abs(fourier_rms(u_ab, 1) - rc.K_UAC1) < 1e-6
    assert math.sqrt(np.mean(u_ab ** 2)) == pytest.approx(rc.ac_voltage(1.0, pulses=24), abs=1e-6)
    assert rc.ac_voltage(1.0) == pytest.approx(rc.K_UAC, rel=1e-12)
    thd = math.sqrt(np.mean(u_ab ** 2) / fourier_rms(u_ab, 1) ** 2 - 1)
    # ideal 24-pulse staircase: THD = sqrt(sum over h = 24k +- 1 of 1/h^2) = 7.57 %
    assert thd == pytest.approx(0.0757, abs=1e-4)
    spec = np.abs(np.fft.rfft(u_ab))[:100] / np.abs(np.fft.rfft(u_ab))[1]
    allowed = {1, *rc.characteristic_harmonics(24, 99)}
    assert max(spec[h] for h in range(2, 100) if h not in allowed) < 1e-9
    assert spec[23] == pytest.approx(1 / 23, rel=2e-3)


def test_dc_per_ac_forms():
    assert rc.dc_per_ac("current-source") == pytest.approx(1.2247, abs=1e-4)
    assert rc.dc_per_ac("paper-eq7") == pytest.approx(2.34, abs=1e-3)
    with pytest.raises(ValueError, match="vs-fed"):
        rc.dc_per_ac("vs-fed")
    with pytest.raises(ValueError, match="multiple of 6"):
        rc.ac_voltage(1.0, pulses=8)


@pytest.mark.parametrize("form", ["current-source", "paper-eq7"])
def test_model_drives_agree_and_balance_power(form):
    p = load_params("paper-1p5mw")
    rp = dataclasses.replace(p.rectifier, form=form)
    u_dc2, p_ac = 1.2247 * p.grid.U_rated, 1.2e6
    res = {}
    for drive, src in (("power", p_ac), ("ac_current", None), ("dc_current", p_ac / u_dc2)):
        comp = rc.rectifier_model(rp, drive=drive)
        if drive == "ac_current":
            src = res["power"]["i_ac"]
        f = comp.output_function(list(comp.y))
        vals = f(x=ca.DM(0, 1), u=ca.DM([u_dc2, src]), z=ca.DM(0, 1))
        res[drive] = {k: float(v) for k, v in vals.items()} | {comp.u[1]: src}
        assert set(comp.units) >= {*comp.u, *comp.y}
    for drive in ("ac_current", "dc_current"):
        for k, v in res["power"].items():
            assert res[drive][k] == pytest.approx(v, rel=1e-12), (drive, k)
    r = res["power"]
    assert r["u_ac"] == pytest.approx(u_dc2 / rc.dc_per_ac(form), rel=1e-12)
    assert math.sqrt(3) * r["u_ac1"] * r["i_ac"] == pytest.approx(p_ac, rel=1e-12)
    assert u_dc2 * r["i_rect"] == pytest.approx(p_ac, rel=1e-12)
    assert r["i_bridge"] * 16 == pytest.approx(r["i_rect"], rel=1e-12)
    if form == "current-source":
        assert r["u_ac"] == pytest.approx(575.0, rel=1e-4)
        assert r["i_rect"] == pytest.approx(rc.K_IDC * r["i_ac"], rel=1e-12)


@pytest.mark.parametrize("form", ["current-source", "paper-eq7"])
@pytest.mark.parametrize("drive", ["power", "ac_current", "dc_current"])
def test_model_jacobian(form, drive):
    p = load_params("paper-1p5mw")
    rp = dataclasses.replace(p.rectifier, form=form)
    comp = rc.rectifier_model(rp, drive=drive)
    val = {"power": 1.1e6, "ac_current": 1100.0, "dc_current": 1500.0}[drive]
    check_jacobian_at(comp, {"u_dc2": 690.0, comp.u[1]: val})


def test_model_rejects_unknown_drive():
    with pytest.raises(ValueError, match="drive"):
        rc.rectifier_model(load_params("paper-1p5mw").rectifier, drive="voltage")
