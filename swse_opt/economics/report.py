"""Markdown of the LCOH study's results file (``benchmarks/results/lcoh_study.json``), for the
block of ``docs/lcoh.md`` between :data:`BEGIN` and :data:`END` (rendered with the annual
report's :func:`swse_opt.annual.report.update_page`).

Besides the tables of the results, the block states where the storage-less plant loses and
where it wins against each battery plant, as the difference of their LCOH split into three
groups of the breakdown (:func:`lcoh_gap`), and the battery price at which each battery plant
ties each storage-less plant (:func:`break_even_factor`: the battery plant's LCOH is linear in
the battery price factor, every battery cost item being proportional to it).
"""

from __future__ import annotations

from ..annual.report import update_page as _update_page

__all__ = ["BEGIN", "END", "study_markdown", "update_page", "lcoh_gap", "break_even_factor",
           "GAP_GROUPS", "PUBLISHED"]

BEGIN = "<!-- lcoh-study:begin (generated from benchmarks/results/lcoh_study.json) -->"
END = "<!-- lcoh-study:end -->"

#: Breakdown items of each group of :func:`lcoh_gap`.
GAP_GROUPS = {
    "yield": ("capex wind", "capex electrolyzer", "opex wind", "opex electrolyzer",
              "opex water"),
    "stack": ("replacement stack",),
    "battery": ("capex bess", "opex bess", "replacement bess"),
}


#: The optimum of the published off-grid study the block is compared with: J. Zhu, Y. Qiu, Y.
#: Zeng, Y. Zhou, S. Chen, T. Zang, B. Zhou, Z. Yu, J. Lin, "Exploring the optimal size of
#: grid-forming energy storage in an off-grid renewable P2H system under multi-timescale energy
#: management", Applied Energy 407 (2026); arXiv:2409.05086 (abstract): LCOH 33.212 CNY/kg =
#: 4.581 USD/kg, battery 17.83 % of CAPEX, battery energy 13.6 % of the sources' rated hourly
#: output, battery degradation 4.87 %/yr; with a 5-s, 10 %/s electrolyzer 3.511 USD/kg.
PUBLISHED = {"lcoh_usd_per_kg": 4.581, "bess_capex_share": 0.1783, "bess_hours": 0.136,
             "bess_fade_per_year": 0.0487, "lcoh_fast_electrolyzer_usd_per_kg": 3.511}


def _comparison(res: dict) -> list[str]:
    """Our ranges beside the published optimum (:data:`PUBLISHED`)."""
    sl, bs, share = [], [], []
    for d in res["sites"].values():
        for key, plants in d["cases"].items():
            if not key.endswith("battery x1"):
                continue
            best = _best(d, key.split(" battery")[0])
            for i, (pl, h) in enumerate(zip(plants, d["battery_h"], strict=True)):
                if h > 0:
                    bs.append(pl["lcoh_per_kg"])
                    share.append(pl["bess_capex_share"])
                elif i == best:
                    sl.append(pl["lcoh_per_kg"])
    pub = PUBLISHED

    def rng(v, k=1.0, fmt=".2f"):
        return f"{min(v) * k:{fmt}}-{max(v) * k:{fmt}}" if v else "-"

    hrs = res["battery_hours"]
    return ["Against the published optimum (Zhu et al., Applied Energy 2026, arXiv:2409.05086; "
            "both sites, both cost sets, battery price x1):", "",
            "| quantity | this study | published |", "|---|---|---|",
            f"| LCOH, storage-less at its best start price (USD/kg) | {rng(sl)} | - |",
            f"| LCOH, battery-formed (USD/kg) | {rng(bs)} | {pub['lcoh_usd_per_kg']:.2f} "
            f"({pub['lcoh_fast_electrolyzer_usd_per_kg']:.2f} with a fast electrolyzer) |",
            f"| ratio to the published LCOH | {rng(sl + bs, 1 / pub['lcoh_usd_per_kg'])} | 1 |",
            f"| battery share of CAPEX | {rng(share, 100, '.1f')} % | "
            f"{100 * pub['bess_capex_share']:.1f} % |",
            f"| battery energy (h at the sources' rating) | {min(hrs):g}-{max(hrs):g} | "
            f"{pub['bess_hours']:.3g} |", ""]


def _f(x, fmt):
    return "-" if x is None else format(x, fmt)


def lcoh_gap(storage_less: dict, battery: dict) -> dict:
    """LCOH of ``storage_less`` minus that of ``battery`` (plant reports), by group (currency/kg).

    ``yield``: the turbine's and electrolyzer's CAPEX and O&M and the water, i.e. the same
    plant costs over a different amount of hydrogen (positive: the storage-less plant makes
    less); ``stack``: stack replacements (positive: it wears its stack faster); ``battery``:
    the battery's CAPEX, O&M and cell replacements (negative: what leaving it out saves). The
    groups sum to the difference of the two LCOHs.
    """
    a, b = storage_less["breakdown"], battery["breakdown"]
    return {g: sum(a.get(k, 0.0) - b.get(k, 0.0) for k in items)
            for g, items in GAP_GROUPS.items()}


def break_even_factor(storage_less_lcoh: float, battery_lcoh: dict) -> float | None:
    """Battery price factor at which a battery plant's LCOH equals ``storage_less_lcoh``.

    ``battery_lcoh`` maps price factors to the battery plant's LCOH (at least two); the LCOH
    is linear in the factor (every battery cost item scales with it), so the line through the
    lowest and highest factor is exact. None when the line is flat. A result below 0 means
    the battery plant is dearer even with a free battery.
    """
    f0, f1 = min(battery_lcoh), max(battery_lcoh)
    c0, c1 = battery_lcoh[f0], battery_lcoh[f1]
    if c1 == c0:
        return None
    return f0 + (storage_less_lcoh - c0) * (f1 - f0) / (c1 - c0)


def _best(d: dict, cname: str):
    """Index of the site's LCOH-minimising storage-less plant under ``cname`` (battery x1)."""
    pl = d["cases"][f"{cname} battery x1"]
    sl = [i for i, h in enumerate(d["battery_h"]) if h == 0]
    return min(sl, key=lambda i: pl[i]["lcoh_per_kg"]) if sl else None


def _period(res: dict, d: dict) -> str:
    m = d["method"]
    if m["kind"] == "representative":
        return (f"days {m['days']} of {m['record_days']} standing for "
                f"{[int(w) for w in m['weights']]} days")
    if res.get("whole_year"):
        return "the whole TMY3 year (8 760 h at 1 s)"
    return f"the first {m['days']:g} days, scaled to a year"


def _price_line(res: dict, site: str) -> str:
    dp = res["derived_start_price"][site]
    c0 = res["start_price_costs"]
    other = ", ".join(f"{v['hot_kg']:.3g} / {v['cold_kg']:.3g} kg under {c}"
                      for c, v in dp.items() if c != c0)
    fs = ", ".join(f"{x:g}" for x in res["start_price_factors"])
    return (f"derived start price {dp[c0]['hot_kg']:.3g} kg hot / {dp[c0]['cold_kg']:.3g} kg "
            f"cold (under {c0}; {other}); the storage-less plant at s x this price for s = "
            f"{fs} (s = 0: every start free and a stopped stack cools; s > 0: hot standby)")


def _plant_table(cg, lc) -> list[str]:
    lines = ["| plant | H2 (t/yr) | starts/yr (cold) | trips/yr | stack life (yr) | battery life "
             "(yr) | curtailed by cause (MWh/yr) | battery share of CAPEX | LCOH current-global | "
             "LCOH low-cost |", "|---|---:|---:|---:|---:|---:|---|---:|---:|---:|"]
    for a, b in zip(cg, lc, strict=True):
        s = a["summary"]
        curt = ", ".join(f"{k} {v / 1e3:.0f}" for k, v in s["curtailment_kwh"].items()
                         if v and v > 0.5e3) or "-"
        lines.append(f"| {a['name']} | {s['h2_kg'] / 1e3:.2f} | {s['starts']:.0f} "
                     f"({s['cold_starts']:.0f}) | "
                     f"{s['trips']:.0f} | {_f(s['stack_life_years'], '.2f')} | "
                     f"{_f(s.get('battery_life_years'), '.1f')} | {curt} | "
                     f"{100 * a['bess_capex_share']:.1f} % | {a['lcoh_per_kg']:.2f} | "
                     f"{b['lcoh_per_kg']:.2f} |")
    return lines


def _summary(d: dict, costs) -> list[str]:
    """What a site's tables say, in one paragraph per cost set: the best storage-less plant
    against the plant without a start price and against the cheapest battery plant."""
    out = []
    for cname in costs:
        pl = d["cases"][f"{cname} battery x1"]
        j = _best(d, cname)
        bs = [i for i, h in enumerate(d["battery_h"]) if h > 0]
        if j is None or not bs:
            continue
        i = min(bs, key=lambda k: pl[k]["lcoh_per_kg"])
        sj, si = pl[j]["summary"], pl[i]["summary"]
        zero = [k for k, s_ in enumerate(d["s"]) if s_ == 0.0]
        g = lcoh_gap(pl[j], pl[i])
        txt = (f"*{cname}*: the best storage-less plant (s = {d['s'][j]:g}) makes "
               f"{sj['h2_kg'] / 1e3:.1f} t/yr with {sj['starts']:.0f} starts "
               f"({sj['cold_starts']:.0f} cold) and a stack life of "
               f"{_f(sj['stack_life_years'], '.2f')} yr")
        if zero and zero[0] != j:
            s0 = pl[zero[0]]["summary"]
            txt += (f" (s = 0: {s0['h2_kg'] / 1e3:.1f} t/yr, {s0['starts']:.0f} starts, "
                    f"{_f(s0['stack_life_years'], '.2f')} yr, LCOH "
                    f"{pl[zero[0]]['lcoh_per_kg']:.2f})")
        txt += (f"; LCOH {pl[j]['lcoh_per_kg']:.2f} against {pl[i]['lcoh_per_kg']:.2f} USD/kg "
                f"for the cheapest battery plant ({pl[i]['name']}, {si['h2_kg'] / 1e3:.1f} "
                f"t/yr, {si['starts']:.0f} starts, stack {_f(si['stack_life_years'], '.1f')} "
                f"yr): {pl[j]['lcoh_per_kg'] - pl[i]['lcoh_per_kg']:+.2f} USD/kg, of which "
                f"yield {g['yield']:+.2f}, stack {g['stack']:+.2f}, battery "
                f"{g['battery']:+.2f}.")
        out += [txt, ""]
    return out


def _check_table(res: dict) -> list[str]:
    """The representative-day estimate of each plant against its whole year."""
    chk = res.get("representative_check")
    if not chk:
        return []
    k = res["compare_k"]
    lines = [f"How far {k} representative days are from the whole year (the same plants, "
             "seed and engine; each day a 24-h run from its own warm-up; hydrogen by the ratio "
             "estimator, the rest by cluster-weighted sums; LCOH under current-global, battery "
             "x1; difference = representative / whole - 1):", "",
             "| site | plant | H2 whole / rep. (t/yr) | H2 difference | starts whole / rep. | "
             "stack life whole / rep. (yr) | LCOH whole / rep. | LCOH difference |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for site, c in chk.items():
        for r in c["rows"]:
            w, p, d = r["whole"], r["representative"], r["relative"]
            lines.append(
                f"| {site.split(' (')[0]} | {r['plant']} | {w['h2_kg'] / 1e3:.2f} / "
                f"{p['h2_kg'] / 1e3:.2f} | {_f(_pct(d['h2_kg']), '+.1f')} % | "
                f"{w['starts']:.0f} / {p['starts']:.0f} | "
                f"{_f(w['stack_life_years'], '.2f')} / {_f(p['stack_life_years'], '.2f')} | "
                f"{_f(w['lcoh_per_kg'], '.2f')} / {_f(p['lcoh_per_kg'], '.2f')} | "
                f"{_f(_pct(d['lcoh_per_kg']), '+.1f')} % |")
    return lines + [""]


def _pct(x):
    return None if x is None else 100.0 * x


def study_markdown(res: dict) -> str:
    """The results block (without the markers)."""
    la0, la1 = res["load_average_before"], res["load_average_after"]
    how = (f"**{res['k_days']} representative days**" if res.get("k_days")
           else "**whole years**" if res.get("whole_year") else f"**{res['days']:g} days**")
    lines = [f"Generated by `benchmarks/bench_lcoh.py` on {res['date'][:16]} UTC "
             f"({res['machine']['platform']}, {res['machine']['cpus']} cores, load average "
             f"{la0[0]:.1f} before and {la1[0]:.1f} after, {res['wall_s'] / 60:.1f} min with "
             f"{res['jobs']} jobs); plant `{res['params']}`; each year from {how} "
             f"({res['estimator']}); turbulence seed {res['seed']}.", ""]
    facs = res["battery_price_factors"]
    costs = res["cost_sets"]
    for site, d in res["sites"].items():
        cg = d["cases"]["current-global battery x1"]
        lc = d["cases"]["low-cost battery x1"]
        bs = [i for i, h in enumerate(d["battery_h"]) if h > 0]
        best = {c: _best(d, c) for c in costs}
        lines += [f"**{site}**: {_period(res, d)}; {_price_line(res, site)}.", "",
                  *_plant_table(cg, lc)]
        for q in d.get("no_hydrogen", []):
            s_ = q["summary"]
            lines += ["", f"*{q['name']}*: no hydrogen in the simulated period (starts/yr "
                      f"{s_['starts']:.0f}): its LCOH is undefined."]
        if all(b is not None for b in best.values()):
            lines += ["", "The storage-less plant's LCOH-minimising start price: " + "; ".join(
                f"s = {d['s'][best[c]]:g} under {c} "
                f"({d['cases'][f'{c} battery x1'][best[c]]['lcoh_per_kg']:.2f} USD/kg)"
                for c in costs) + "."]
        else:
            best = {}
        if best:
            lines += ["", "Sensitivity to the battery price (LCOH, USD/kg, battery CAPEX "
                      + " / ".join(f"x{f:g}" for f in facs) + "), and the battery price factor "
                      "at which the battery plant ties the best storage-less plant of each "
                      "cost set:", "",
                      "| plant | current-global | low-cost | ties the best storage-less plant "
                      "(current-global / low-cost) |", "|---|---|---|---:|"]
        for i in bs if best else []:
            cells, be = [], []
            for cname in costs:
                v = {f: d["cases"][f"{cname} battery x{f:g}"][i]["lcoh_per_kg"] for f in facs}
                cells.append(" / ".join(f"{v[f]:.2f}" for f in facs))
                be.append(_f(break_even_factor(
                    d["cases"][f"{cname} battery x1"][best[cname]]["lcoh_per_kg"], v), ".2f"))
            lines.append(f"| {cg[i]['name']} | {cells[0]} | {cells[1]} | {' / '.join(be)} |")
        if best:
            j = best["current-global"]
            lines += ["", "Where the best storage-less plant (current-global) loses and wins: "
                      "its LCOH minus the battery plant's, split into yield (the same turbine "
                      "and electrolyzer costs over its hydrogen), stack replacements and the "
                      "battery it does without (USD/kg):", "",
                      "| storage-less | battery plant | H2 difference (t/yr) | yield | stack | "
                      "battery | LCOH difference |", "|---|---|---:|---:|---:|---:|---:|"]
            for i in bs:
                g = lcoh_gap(cg[j], cg[i])
                dh = (cg[j]["summary"]["h2_kg"] - cg[i]["summary"]["h2_kg"]) / 1e3
                lines.append(f"| {cg[j]['name']} | {cg[i]['name']} | {dh:+.1f} | "
                             f"{g['yield']:+.2f} | {g['stack']:+.2f} | {g['battery']:+.2f} | "
                             f"{cg[j]['lcoh_per_kg'] - cg[i]['lcoh_per_kg']:+.2f} |")
        lines += ["", *_summary(d, costs)]
    lines += _check_table(res)
    lines += _comparison(res)
    return "\n".join(lines).rstrip()


def update_page(page, results_file) -> bool:
    """Render :func:`study_markdown` of ``results_file`` into ``page``; True when it changed."""
    return _update_page(page, results_file, study_markdown, BEGIN, END)
