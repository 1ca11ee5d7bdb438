"""swse-opt lcoh: the JSON's cash flows give back its LCOH, the breakdown sums to it, the
storage-less and battery plants see the same wind energy; bad input is one line."""

from __future__ import annotations

import json

import numpy as np
import numpy_financial as npf
import pytest

from swse_opt.cli import main
from swse_opt.economics.plants import year_summary


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("lcoh")
    out, fig = d / "lcoh.json", d / "lcoh.png"
    rc = main(["lcoh", "--days", "0.05", "--start-hour", "8", "--bess", "1500,750",
               "--costs", "low-cost", "--out", str(out), "--plot", str(fig), "--quiet"])
    assert rc == 0
    assert fig.stat().st_size > 1000
    return json.loads(out.read_text())


@pytest.mark.slow
def test_lcoh_is_recomputed_from_the_json_cash_flows(report):
    assert [p["name"] for p in report["plants"]] == ["storage-less", "bess 1500 kW / 750 kWh"]
    for p in report["plants"]:
        r = p["discount_rate"]
        cf = p["cash_flows"]
        years = np.array([c["year"] for c in cf])
        cost = np.array([c["capex"] + c["opex"] + c["replacement"] for c in cf])
        h2 = np.array([c["h2_kg"] for c in cf])
        # npv from the first construction year, brought to year 0
        shift = (1 + r) ** -years[0]
        assert np.all(np.diff(years) == 1)
        value = npf.npv(r, cost) * shift / (npf.npv(r, h2) * shift)
        assert value == pytest.approx(p["lcoh_per_kg"], rel=1e-12)
        assert sum(p["breakdown"].values()) == pytest.approx(p["lcoh_per_kg"], rel=1e-12)
    sl, bess = report["plants"]
    assert sl["bess_capex_share"] == 0.0 and 0 < bess["bess_capex_share"] < 0.5
    assert bess["summary"]["e_wind_kwh"] == pytest.approx(sl["summary"]["e_wind_kwh"], rel=1e-12)
    assert report["method"]["kind"] == "period"


@pytest.mark.parametrize("argv, text", [
    (["--bess", "0,10"], "--bess '0,10'"),
    (["--bess", "1500"], "KW,KWH"),
    (["--costs", "no-such-set"], "no-such-set"),
    (["--representative", "0"], "representative"),
    (["--out", "x.txt"], "--out"),
])
def test_bad_input_is_one_line(argv, text, capsys):
    assert main(["lcoh", "--days", "0.05", "--quiet", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swse-opt: error:") and "\n" not in err and text in err


class _R:
    """A stand-in result: summary and hourly of a plant's period."""

    def __init__(self, h2, hours, du, life=None):
        import pandas as pd

        self.summary = {"h2_kg": h2, "hours": hours, "e_ael_kwh": 50.0 * h2, "du_mV": du,
                        "eol_rise_mV": 200.0, "starts": 2, "curtailment_kwh": {"ramp": 1.0},
                        "e_wind_kwh": 60.0 * h2}
        if life is not None:
            self.summary.update(battery_life_years=life, bess_kw=1.0, bess_kwh=1.0)
        self.hourly = pd.DataFrame({"u_cell_V": [2.0] * int(hours),
                                    "e_ael_kwh": [50.0 * h2 / hours] * int(hours)})


def test_year_summary_scales_periods_and_weights_days():
    y = year_summary(_R(10.0, 24, 1.0, life=5.0))
    assert y["h2_kg"] == pytest.approx(3650.0)
    assert y["du_mV_per_year"] == pytest.approx(365.0)
    assert y["stack_life_years"] == pytest.approx(200.0 / 365.0)
    assert y["battery_life_years"] == pytest.approx(5.0)
    # two medoid days standing for 3 and 1 days of a 4-day record
    y = year_summary([_R(10.0, 24, 1.0, 4.0), _R(2.0, 24, 3.0, 2.0)], [3, 1])
    assert y["h2_kg"] == pytest.approx((30 + 2) * 365 / 4)
    assert y["du_mV"] == pytest.approx((3 + 3) * 365 / 4)
    assert y["battery_life_years"] == pytest.approx(1 / ((3 / 4 + 1 / 2) / 4))
    assert y["curtailment_kwh"]["ramp"] == pytest.approx(4 * 365 / 4)
    assert y["u_cell_V"] == pytest.approx(2.0)


def test_start_price_and_carried_state_reach_the_storage_less_year(tmp_path):
    """``--start-cost-kg`` and ``--carry-state`` give the storage-less plant the annual engine's
    options: its summary is the engine's own run of the same period with the same options."""
    from swse_opt.annual import run_annual
    from swse_opt.economics.plants import storage_less_options

    out = tmp_path / "lcoh.json"
    rc = main(["lcoh", "--params", "paper-1p5mw", "--days", "0.5", "--start-hour", "27",
               "--start-cost-kg", "0.5,5", "--carry-state", "--out", str(out), "--quiet"])
    assert rc == 0
    sl = json.loads(out.read_text())["plants"][0]
    res = run_annual("paper-1p5mw", None, "greedy", days=0.5, start_hour=27,
                     **storage_less_options(0.5, 5.0, carry_state=True))
    assert res.summary["h2_kg"] > 0 and res.summary["hours_standby"] > 0   # priced: standby
    scale = 8760.0 / 12.0
    assert sl["summary"]["h2_kg"] == pytest.approx(res.summary["h2_kg"] * scale, rel=1e-9)
    assert sl["summary"]["starts"] == pytest.approx(res.summary["starts"] * scale, rel=1e-9)


def test_carry_state_with_representative_days_is_one_line(capsys):
    assert main(["lcoh", "--representative", "2", "--carry-state", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swse-opt: error:") and "\n" not in err and "--carry-state" in err
