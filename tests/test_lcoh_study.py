"""The LCOH study's whole-year path (``benchmarks/bench_lcoh.py``): the storage-less plant runs
on the compiled engine with the state carried from day to day and its year is the engine's,
and every LCOH of the start-price sweep is recomputable from the written cash flows."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "lcoh_study.json"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_lcoh",
                                                  REPO / "benchmarks" / "bench_lcoh.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_whole_year_path_carries_the_state_and_gives_the_engines_totals(monkeypatch):
    from swse_opt import load_params
    from swse_opt.annual import load_wind_year, run_annual
    from swse_opt.economics import plants

    p = load_params("paper-1p5mw")
    wy = load_wind_year()
    # a tenth of a derived-like price (hot, cold kg): small enough to start on two days
    opts, desc = _bench().sweep_options({"current-global": {"hot_kg": 5.0, "cold_kg": 50.0}},
                                        0.1, carry_state=True)
    assert desc["start_cost_kg"] == pytest.approx(0.5) and desc["standby"]
    seen = []

    def spy(*a, **kw):
        seen.append(kw)
        return run_annual(*a, **kw)

    monkeypatch.setattr(plants, "run_annual", spy)
    days, h0 = 2.0, 24 * 5                  # two windy days of January
    plan = plants.plan_plants(p, wy, [], days=days, start_hour=h0, annual_options=opts)
    year = dict(plants.simulate_plans([plan])[0]["years"])["storage-less"]
    assert len(seen) == 1 and seen[0]["carry_state"] is True
    assert seen[0]["engine"] == "compiled" and seen[0]["standby"] is True
    assert seen[0]["days"] == days and seen[0]["start_hour"] == h0
    # the engine's own run of the same period, its totals scaled by 8760 h / 48 h
    ref = run_annual(p, wy, "greedy", days=days, start_hour=h0, engine="compiled",
                     carry_state=True, standby=True, warmup_s=3600,
                     scheduler_options={"start_cost_kg": 0.5, "cold_start_cost_kg": 5.0}).summary
    f = 8760.0 / (24.0 * days)
    assert ref["starts"] > 0 and ref["h2_kg"] > 0
    for k in ("h2_kg", "e_wind_kwh", "e_ael_kwh", "starts", "cold_starts", "hours_on", "du_mV"):
        assert year[k] == pytest.approx(f * ref[k], rel=1e-12), k
    for c, v in ref["curtailment_kwh"].items():
        assert year["curtailment_kwh"][c] == pytest.approx(f * v, rel=1e-12, abs=1e-9), c
    assert year["stack_life_years"] == pytest.approx(
        ref["eol_rise_mV"] / (f * ref["du_mV"]), rel=1e-12)


def test_the_sweep_lcoh_is_recomputed_from_its_cash_flows_and_the_best_s_is_the_minimum():
    npf = pytest.importorskip("numpy_financial")
    import numpy as np

    if not RESULTS.is_file():
        pytest.skip("no benchmarks/results/lcoh_study.json (run benchmarks/bench_lcoh.py)")
    res = json.loads(RESULTS.read_text())
    factors = res["start_price_factors"]
    assert len(factors) >= 3 and 0.0 in factors
    for site, d in res["sites"].items():
        no_h2 = {q["s"] for q in d.get("no_hydrogen", [])}
        priced = [s for s in d["s"] if s is not None]
        assert sorted(priced + sorted(no_h2)) == sorted(factors), site  # every s accounted
        for cname in res["cost_sets"]:
            plants = d["cases"][f"{cname} battery x1"]
            lcoh = {}
            for pl, s in zip(plants, d["s"], strict=True):
                if s is None:
                    continue
                r, cf = pl["discount_rate"], pl["cash_flows"]
                cost = np.array([c["capex"] + c["opex"] + c["replacement"] for c in cf])
                h2 = np.array([c["h2_kg"] for c in cf])
                lcoh[s] = npf.npv(r, cost) / npf.npv(r, h2)
                assert lcoh[s] == pytest.approx(pl["lcoh_per_kg"], rel=1e-12)
                # the storage-less plant has no battery and is the same at every battery price
                assert pl["bess_capex_share"] == 0.0
            assert d["best_s"][cname] == min(lcoh, key=lcoh.get), (site, cname)
