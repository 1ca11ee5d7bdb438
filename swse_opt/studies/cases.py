"""The paper's five case studies: run them and set the measured numbers next to the paper's."""

from __future__ import annotations

import numpy as np

from ..simulation import SimulationResult, load_scenario, simulate

__all__ = ["case_metrics", "compare_with_paper"]


def _at(res: SimulationResult, key: str, t: float) -> float:
    return float(res.signals[key][int(np.argmin(np.abs(res.t_s - t)))])


def _first(res: SimulationResult, kind: str, detail: str = "") -> float:
    for e in res.events:
        if e.kind == kind and e.detail.startswith(detail):
            return e.t_s
    return float("nan")


def case_metrics(k: int, res: SimulationResult) -> list[tuple[str, float]]:
    """Measured quantities of case ``k`` comparable with the paper (name, value)."""
    s = res.signals
    u = s["u_ac_pu"][s["u_ac_pu"] > 0]
    if k == 1:
        late = (res.t_s > 4.0) & (res.t_s < 7.0) | (res.t_s > 8.0)
        return [("P_DFIG at 9 m/s (pu)", _at(res, "p_dfig_pu", 2.9)),
                ("P_AEL at 9 m/s (pu)", _at(res, "p_ael_pu", 2.9)),
                ("P_DFIG at 11 m/s, t = 7 s (pu)", _at(res, "p_dfig_pu", 6.99)),
                ("omega at 9 m/s (pu)", _at(res, "omega_pu", 2.9)),
                ("omega at 11 m/s, t = 7 s (pu)", _at(res, "omega_pu", 6.99)),
                ("max |U_ac - 1| 1 s after the steps (pu)",
                 float(np.max(np.abs(s["u_ac_pu"][late] - 1.0)))),
                ("frequency range (Hz)", float(np.ptp(s["f_hz"])))]
    if k == 2:
        return [("omega reaches its limit (s)", _first(res, "limit", "omega_max")),
                ("max omega (pu)", float(np.max(s["omega_pu"]))),
                ("max pitch (deg)", float(np.max(s["beta"]))),
                ("U_ac range (pu)", float(np.ptp(u)))]
    if k == 3:
        return [("AEL reaches rating (s)", _first(res, "limit", "p_ael_rated")),
                ("overvoltage trip (s)", _first(res, "trip", "overvoltage")),
                ("max U_ac before trip (pu)", float(np.max(u)))]
    if k == 4:
        return [("N -> E (s)", _first(res, "mode", "N->E")),
                ("E -> N (s)", _first(res, "mode", "E->N")),
                ("max U_ac (pu)", float(np.max(u))), ("min U_ac (pu)", float(np.min(u))),
                ("tripped", float(res.tripped))]
    modes = [e.t_s for e in res.events_of("mode")]
    return [("mode changes", float(len(modes))),
            ("first E interval (s)", _e_interval(res)),
            ("max U_ac (pu)", float(np.max(u))), ("min U_ac (pu)", float(np.min(u))),
            ("max P_AEL (pu)", float(np.max(s["p_ael_pu"]))),
            ("hydrogen (kg)", float(s["h2_kg"][-1])), ("tripped", float(res.tripped))]


def _e_interval(res: SimulationResult) -> str:
    e = res.mode == "E"
    if not e.any():
        return "none"
    i0 = int(np.argmax(e))
    rest = np.flatnonzero(~e[i0:])
    i1 = i0 + int(rest[0]) if rest.size else len(e) - 1
    return f"{res.t_s[i0]:.2f}-{res.t_s[i1]:.2f}"


_PAPER = {
    1: ["0.48", "0.40", "0.82", "0.5", "0.75", "held at rated", "constant 50 Hz"],
    2: ["5.3", "1.2 (limit)", "acts after 5.3 s", "stable"],
    3: ["3-6 s window", "yes (blackout)", "surge"],
    4: ["3.8", "6.7", "between rated and max", "-", "no"],
    5: ["5", "2.4-10.2", "within limits", "within limits", "0.6 (rated)", "not reported", "no"],
}


def compare_with_paper(t_end: float | None = None):
    """Run the five cases; DataFrame ``case, quantity, paper, swse_opt``."""
    import pandas as pd

    rows = []
    for k in range(1, 6):
        sc = load_scenario(f"case{k}")
        res = simulate(None, sc, t_end=None if t_end is None else min(t_end, sc.t_end))
        for (name, val), paper in zip(case_metrics(k, res), _PAPER[k], strict=True):
            txt = val if isinstance(val, str) else f"{val:.3g}"
            rows.append((k, name, paper, txt))
    return pd.DataFrame(rows, columns=["case", "quantity", "paper", "swse_opt"])
