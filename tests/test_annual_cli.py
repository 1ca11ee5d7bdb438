"""``swse-opt annual``: a short run writes the hourly table and a detailed day; bad input is
one line."""

from __future__ import annotations

import pandas as pd
import pytest

from swse_opt.annual import HOURLY_COLUMNS
from swse_opt.cli import main


@pytest.mark.slow
def test_annual_one_hour_writes_table_and_trace(tmp_path, capsys):
    out = tmp_path / "year.csv"
    rc = main(["annual", "--days", "0.04", "--chunk-hours", "1", "--warmup", "30", "--quiet",
               "--out", str(out), "--detail", "0"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "hydrogen" in text and "degradation" in text
    df = pd.read_csv(out, comment="#")
    assert list(df.columns) == ["time", *HOURLY_COLUMNS] and len(df) == 1
    det = pd.read_csv(tmp_path / "year.day0.csv", comment="#")
    assert len(det) == 3600
    assert det["h2"].sum() == pytest.approx(df["h2_kg"].iloc[0], rel=1e-9, abs=1e-12)
    assert (tmp_path / "year.csv.chunks" / "chunk_00000.npz").is_file()


@pytest.mark.parametrize("argv, text", [
    (["annual", "--out", "x.txt"], "parquet or .csv"),
    (["annual", "--out", "x.csv", "--days", "400"], "hours"),
    (["annual", "--out", "x.csv", "--wind-year", "/nonexistent.csv"], "does not exist"),
])
def test_annual_errors_are_one_line(argv, text, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("swse-opt: error:") and text in err[0]


def test_annual_bad_turbulence_is_a_usage_error(capsys):
    assert main(["annual", "--out", "x.csv", "--turbulence", "Z"]) == 2
    assert "IEC class" in capsys.readouterr().err


@pytest.mark.parametrize("life_years, warned", [(0.03, True), (0.999, True), (10.26, False)])
def test_summary_warns_when_the_stack_wears_out_within_a_year(life_years, warned):
    """Free starts on a gusty site wear the stack out in weeks: the summary says so, with the
    starts a year scaled from the period (127 starts in 48 h -> 23 178 a year)."""
    from types import SimpleNamespace

    from swse_opt.annual.aggregate import summary_lines

    s = {"scheduler": "greedy", "params": "paper-1p5mw", "hours": 48.0, "chunks": 2,
         "wall_s": 1.0, "h2_kg": 100.0, "specific_energy_kwh_per_kg": 50.0,
         "e_wind_kwh": 1e4, "e_avail_kwh": 1e4, "e_ael_kwh": 5e3, "full_load_hours": 3.0,
         "curtailment_kwh": {"ramp": 0.0}, "e_rotor_kwh": 0.0, "starts": 127,
         "cold_starts": 5, "stops": 127, "trips": 0, "hours_hot": 20.0, "hours_standby": 0.0,
         "hours_cold": 28.0, "T_stack_mean_C": 60.0, "du_mV": 1.0, "du_mV_per_year": 180.0,
         "stack_life_years": life_years, "stack_replacements": 0}
    lines = summary_lines(SimpleNamespace(summary=s))
    warn = [x for x in lines if x.startswith("warning")]
    assert bool(warn) == warned
    if warned:
        assert f"{life_years:.2f} yr" in warn[0] and "23178 starts a year" in warn[0]
        assert "--start-cost-kg" in warn[0]
