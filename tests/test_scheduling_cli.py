"""``swse-opt schedule``: the CLI layer over :func:`swse_opt.scheduling.api.schedule`."""

import pandas as pd

from swse_opt.cli import main
from swse_opt.scheduling.api import schedule, summary_lines


def test_schedule_case_writes_setpoints_and_plot(tmp_path, capsys):
    out, fig = tmp_path / "sp.csv", tmp_path / "fig.png"
    rc = main(["schedule", "--case", "2", "--method", "convex", "--quiet", "--out", str(out),
               "--plot", str(fig)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "% of the clairvoyant bound" in text and "solve time     median" in text
    df = pd.read_csv(out)
    for col in ("t_s", "v_wind_mps", "p_ael_pu", "p_dfig_pu", "omega_pu", "beta_deg", "ael_on",
                "h2_kg", "status", "solve_time_s"):
        assert col in df.columns
    assert fig.stat().st_size > 1000


def test_schedule_wind_csv(tmp_path):
    csv = tmp_path / "w.csv"
    pd.DataFrame({"t_s": [0.0, 30.0, 60.0], "v_mps": [9.0, 11.0, 8.0]}).to_csv(csv, index=False)
    res = schedule("paper-1p5mw", wind=csv, method="greedy-paper", bound=False)
    assert len(res) == 60
    assert any("scheduler      greedy-paper" in s for s in summary_lines(res))


def test_schedule_errors_are_one_line_exit_2(tmp_path, capsys):
    assert main(["schedule", "--case", "99", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swse-opt: error:") and len(err.strip().splitlines()) == 1
    assert main(["schedule", "--case", "2", "--horizon", "2.5", "--method", "convex",
                 "--quiet"]) == 2
    assert "2.5" in capsys.readouterr().err
