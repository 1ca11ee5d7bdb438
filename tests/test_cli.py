"""The command line: tables, files, and one-line errors with a non-zero exit."""

import pandas as pd
import pytest

from swse_opt.cli import main


def test_curves(tmp_path, capsys):
    out = tmp_path / "c.csv"
    png = tmp_path / "c.png"
    assert main(["curves", "--params", "paper-1p5mw", "--wind", "9,11,12", "--out", str(out),
                 "--plot", str(png)]) == 0
    df = pd.read_csv(out)
    assert list(df["v_wind_mps"]) == [9, 11, 12] and png.stat().st_size > 1000
    assert df["p_dfig_pu"].iloc[0] == pytest.approx(0.48, abs=2e-3)


def test_curves_case3_reason(capsys):
    assert main(["curves", "--params", "paper-1p5mw-ael60", "--wind", "12", "--mode", "N"]) == 0
    assert "do not intersect" in capsys.readouterr().out


@pytest.mark.parametrize("argv, text", [
    (["curves", "--params", "nope", "--wind", "9"], "unknown parameter set 'nope'"),
    (["curves", "--wind", "9,x"], "malformed wind list"),
    (["simulate", "--case", "7"], "argument --case: must be one of 1, 2, 3, 4, 5"),
    (["simulate", "--scenario", "nope"], "unknown scenario"),
    (["simulate", "--case", "1", "--t-end", "-1"], "--t-end: must be a positive number"),
    (["simulate", "--case", "1", "--wind-file", "/no/such.csv"], "such.csv"),
])
def test_errors_are_one_line(argv, text, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert text in err and "Traceback" not in err


def test_simulate_files(tmp_path, capsys):
    out, ev = tmp_path / "r.csv", tmp_path / "e.csv"
    assert main(["simulate", "--case", "3", "--quiet", "--out", str(out), "--events",
                 str(ev)]) == 0   # a trip is a result, not an error
    assert "overvoltage" in capsys.readouterr().out
    e = pd.read_csv(ev)
    assert list(e.columns) == ["t_s", "kind", "detail"] and "trip" in set(e["kind"])
    assert "u_ac_pu" in pd.read_csv(out).columns


def test_simulate_measured_wind(tmp_path, capsys):
    w = tmp_path / "w.csv"
    w.write_text("t_s,v_mps\n0,9\n2,10\n4,9.5\n")
    assert main(["simulate", "--case", "1", "--wind-file", str(w), "--t-end", "4", "--quiet"]) == 0
