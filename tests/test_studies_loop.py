"""swse_opt.studies.loop: the README's schedulers-in-the-loop table (on a short wind)."""

import pytest

from swse_opt.steady.operating_point import stack_state
from swse_opt.studies.loop import in_the_loop_table


def test_in_the_loop_table_short(params60):
    """One plant, a 6-s turbulent wind: the built-in logic first, then greedy, convex and NMPC;
    no trip, the bus within its limits, and no method above the hydrogen of the electrolyzer
    at its rating for the whole run (Faraday at the rated stack current)."""
    df = in_the_loop_table(t_long_s=6.0, plants=("paper-1p5mw-ael60",), with_case5=False)
    assert list(df.plant) == ["paper-1p5mw-ael60"] * 4
    assert set(df.wind) == {"turbulent 6 s"}
    assert df.method.iloc[0] == "paper N/E logic" and len(set(df.method)) == 4
    g = params60.grid
    assert not df.tripped.any()
    assert (df.u_ac_max_pu <= g.U_max / g.U_rated + 1e-6).all()
    h2_rated = stack_state(params60, params60.electrolyzer.P_rated / params60.P_base)[2] * 6.0 / 3600
    assert ((df.h2_kg > 0) & (df.h2_kg <= h2_rated)).all()
    # a 6-s start from the steady state leaves little to gain: every method within 10 %
    assert df.h2_kg.max() == pytest.approx(df.h2_kg.min(), rel=0.1)
