"""Issue-12 hydrogen target on a short wind: convex and NMPC at >= 99.5 % of the offline optimum,
zero trips (the README's tables check the same on five 600-s winds)."""

import pytest

from swse_opt.scheduling import offline_optimum
from swse_opt.studies.hydrogen import default_schedulers, readme_wind, schedule_of


@pytest.mark.slow
def test_convex_and_nmpc_reach_99_5_pct_of_the_offline_optimum_on_a_short_wind(params):
    """120 s of class-A turbulence at 10 m/s (seed 7), perfect forecast, the table's settings.
    The offline optimum starts from the clairvoyant LP's pattern and from both runs (so it is at
    least their local improvement) and ends with at least the rotor speed the runs end with
    (without that it spends the rotor's energy at the end, and convex made 98.7 % of it); the
    schedulers must come within 0.5 % of it."""
    v = readme_wind(7, 10.0, 120.0)
    makers = default_schedulers(params)
    runs = {m: makers[m]().run(v, bound=False) for m in ("convex", "NMPC-20")}
    w_end = min(float(r.columns["omega_end_pu"][-1]) for r in runs.values())
    off = offline_optimum(params, v, bound=False, time_budget_s=None, max_solves=4,
                          guesses=[schedule_of(r) for r in runs.values()], omega_end_pu=w_end)
    viol = off.violations
    assert viol["trips"] == 0 and viol["balance_violations"] == 0 and off.slack_max <= 1e-7
    for name, res in runs.items():
        t = res.totals
        assert t.trips == 0 and t.ramp_violations == 0 and t.balance_violations == 0, name
        assert t.h2_kg >= 0.995 * off.h2_kg, (name, t.h2_kg, off.h2_kg)
