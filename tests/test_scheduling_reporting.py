"""What a user sees of a schedule run: the in-the-loop plot and summary, fallback reasons, the
progress bar (regressions of issue 11, items 1a, 1l, 1m)."""

import numpy as np
import pytest

from swse_opt import load_scenario
from swse_opt.cli import main
from swse_opt.scheduling import GreedyScheduler, PlantState, Setpoint
from swse_opt.scheduling.api import summary_lines
from swse_opt.scheduling.in_the_loop import run_in_the_loop
from swse_opt.scheduling.types import fallback_message, fallback_reason


class _Flaky(GreedyScheduler):
    """Greedy, except that steps 1 and 2 raise and step 3 returns an unusable status."""

    def _setup(self):
        super()._setup()
        self.name = "flaky"

    def reset(self):
        self.k = 0

    def _solve(self, state, forecast):
        self.k += 1
        if self.k in (2, 3):
            raise RuntimeError(f"step {self.k} exploded")
        if self.k == 4:
            return Setpoint(0.0, 0.0, 0.0, False, "E", "solver-error", "HiGHS: Time limit 1.5", 0.0)
        return super()._solve(state, forecast)


def test_fallback_reasons_classify_every_fallback_form():
    assert fallback_reason(fallback_message("x", exception=ValueError("bad 3.2"))
                           + "; clipped to [0.1, 0.2]") == "solver exception ValueError"
    assert (fallback_reason(fallback_message("x", status="failed", detail="OSQP: 12 iterations"))
            == "status 'failed': OSQP: # iterations")
    assert (fallback_reason(fallback_message("x", overrun_ms=(3.0, 1.0)))
            == "solve time over max_solve_time_s")
    assert fallback_reason("stop deferred: ramping down") == "other"


def test_schedule_summary_counts_fallback_reasons(params):
    res = _Flaky(params).run(np.full(8, 10.0), bound=False)
    t = res.totals
    assert t.fallbacks == 3
    assert t.fallback_reasons == (("solver exception RuntimeError", 2),
                                  ("status 'solver-error': HiGHS: Time limit #", 1))
    line = next(s for s in summary_lines(res) if s.startswith("violations"))
    assert line.endswith("fallbacks 3 (2 x solver exception RuntimeError, "
                         "1 x status 'solver-error': HiGHS: Time limit #)")


@pytest.fixture(scope="module")
def flaky_in_the_loop(params60):
    return run_in_the_loop(params60, load_scenario("case5").wind, _Flaky(params60), t_end=6.0)


def test_in_the_loop_summary_is_the_schedule_summary(flaky_in_the_loop):
    r = flaky_in_the_loop
    t = r.totals
    assert t.n_steps == 6 and t.fallbacks == 3
    assert t.h2_kg == pytest.approx(r.simulation.summary()["h2_kg"], rel=1e-12)
    assert 0 < t.bound_pct < 150 and np.isfinite(t.bound_h2_kg)
    lines = summary_lines(r)
    assert lines[0] == "scheduler      flaky in the loop, 6 steps of 1 s"
    assert f"{t.h2_kg:.4f} kg, {t.bound_pct:.2f} % of the clairvoyant bound" in lines[1]
    assert "fallbacks 3 (2 x solver exception RuntimeError" in lines[4]
    # the comparison table no longer counts projected or soft steps as fallbacks
    assert r.summary()["fallbacks"] == 3


def test_in_the_loop_result_plots(flaky_in_the_loop, tmp_path):
    fig = flaky_in_the_loop.plot()
    assert len(fig.axes) == 4 and "flaky in the loop" in fig.axes[0].get_title()
    labels = [ln.get_label() for ln in fig.axes[1].get_lines()]
    assert "p_ael setpoint" in labels and "p_ael (simulated)" in labels
    fig.savefig(tmp_path / "f.png")


def test_cli_in_the_loop_writes_the_plot(tmp_path, capsys):
    png = tmp_path / "x.png"
    rc = main(["schedule", "--case", "5", "--method", "greedy", "--in-the-loop", "--t-end", "3",
               "--plot", str(png), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0 and png.stat().st_size > 1000
    assert "in the loop, 3 steps" in out and "% of the clairvoyant bound" in out


def test_progress_bar_starts_after_the_first_step(params, monkeypatch):
    """The first step (compilation, warm-up) is not in the bar's rate: the bar is created after
    it, with it as ``initial``."""
    import tqdm.auto

    log = []

    class Bar:
        def __init__(self, total, initial, **kw):
            log.append(("bar", total, initial))
            self.n = initial

        def update(self, n):
            self.n += n

        def close(self):
            log.append(("close", self.n))

    class Logged(GreedyScheduler):
        def _solve(self, state: PlantState, forecast):
            log.append(("step", state.t_s))
            return super()._solve(state, forecast)

    monkeypatch.setattr(tqdm.auto, "tqdm", Bar)
    Logged(params).run(np.full(4, 10.0), bound=False, progress=True)
    assert log == [("step", 0.0), ("bar", 4, 1), ("step", 1.0), ("step", 2.0), ("step", 3.0),
                   ("close", 4)]
