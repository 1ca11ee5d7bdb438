"""The paper's five case studies: run them and set the measured numbers next to the paper's.

The paper's numbers live in one place, the ``[paper]`` table of each scenario file
(``models/scenarios/caseN.toml``); this module holds only how each quantity is measured on a
simulation (:data:`METRICS`, keyed by the same names) and which of them the default parameter
set was fitted to (:data:`CALIBRATION_TARGETS`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from ..simulation import SimulationResult, load_scenario, simulate

__all__ = ["METRICS", "CALIBRATION_TARGETS", "REALISTIC", "case_metrics", "compare_with_paper"]


def _at(res: SimulationResult, key: str, t: float) -> float:
    """Signal ``key`` at the sample nearest ``t`` (s); NaN when the run ends before ``t``."""
    if t > res.t_s[-1] + 1e-9:
        return float("nan")
    return float(res.signals[key][int(np.argmin(np.abs(res.t_s - t)))])


def _first(res: SimulationResult, kind: str, detail: str = "") -> float:
    for e in res.events:
        if e.kind == kind and e.detail.startswith(detail):
            return e.t_s
    return float("nan")


def _u_live(res: SimulationResult) -> np.ndarray:
    """AC voltage (pu) while the bus is energised."""
    u = res.signals["u_ac_pu"]
    return u[u > 0]


def _u_dev_after_steps(res: SimulationResult) -> float:
    """max |U_ac - 1| (pu) from 1 s after each of case 1's wind steps (3 s, 7 s)."""
    t = res.t_s
    late = ((t > 4.0) & (t < 7.0)) | (t > 8.0)
    if not late.any():
        return float("nan")
    return float(np.max(np.abs(res.signals["u_ac_pu"][late] - 1.0)))


def _e_interval(res: SimulationResult) -> tuple[float, float]:
    """Start and end (s) of the first E-mode (droop) interval; NaN when there is none."""
    e = res.mode == "E"
    if not e.any():
        return float("nan"), float("nan")
    i0 = int(np.argmax(e))
    rest = np.flatnonzero(~e[i0:])
    i1 = i0 + int(rest[0]) if rest.size else len(e) - 1
    return float(res.t_s[i0]), float(res.t_s[i1])


Metric = tuple[str, Callable[[SimulationResult], float]]

METRICS: dict[int, dict[str, Metric]] = {
    1: {
        "p_dfig_9_pu": ("P_DFIG at 9 m/s (pu)", lambda r: _at(r, "p_dfig_pu", 2.9)),
        "p_ael_9_pu": ("P_AEL at 9 m/s (pu)", lambda r: _at(r, "p_ael_pu", 2.9)),
        "p_dfig_11_pu": ("P_DFIG at 11 m/s, t = 7 s (pu)", lambda r: _at(r, "p_dfig_pu", 6.99)),
        "omega_9_pu": ("omega at 9 m/s (pu)", lambda r: _at(r, "omega_pu", 2.9)),
        "omega_11_pu": ("omega at 11 m/s, t = 7 s (pu)", lambda r: _at(r, "omega_pu", 6.99)),
        "u_ac_dev_pu": ("max |U_ac - 1| from 1 s after each step (pu)", _u_dev_after_steps),
    },
    2: {
        "omega_limit_s": ("omega reaches its limit (s)", lambda r: _first(r, "limit", "omega_max")),
        "omega_max_pu": ("max omega (pu)", lambda r: float(np.max(r.signals["omega_pu"]))),
        "beta_max_deg": ("max pitch (deg)", lambda r: float(np.max(r.signals["beta"]))),
        "u_ac_range_pu": ("U_ac range, max - min (pu)", lambda r: float(np.ptp(_u_live(r)))),
    },
    3: {
        "ael_rated_s": ("AEL reaches its rating (s)", lambda r: _first(r, "limit", "p_ael_rated")),
        "trip": ("overvoltage trip (s)", lambda r: _first(r, "trip", "overvoltage")),
        "u_ac_max_pu": ("max U_ac before the trip (pu)", lambda r: float(np.max(_u_live(r)))),
    },
    4: {
        "n_to_e_s": ("N -> E (s)", lambda r: _first(r, "mode", "N->E")),
        "e_to_n_s": ("E -> N (s)", lambda r: _first(r, "mode", "E->N")),
        "u_ac_max_pu": ("max U_ac (pu)", lambda r: float(np.max(_u_live(r)))),
        "u_ac_min_pu": ("min U_ac (pu)", lambda r: float(np.min(_u_live(r)))),
        "tripped": ("tripped", lambda r: bool(r.tripped)),
    },
    5: {
        "mode_changes": ("mode changes", lambda r: float(len(r.events_of("mode")))),
        "droop_from_s": ("first droop (E-mode) interval starts (s)", lambda r: _e_interval(r)[0]),
        "droop_to_s": ("first droop (E-mode) interval ends (s)", lambda r: _e_interval(r)[1]),
        "u_ac_max_pu": ("max U_ac (pu)", lambda r: float(np.max(_u_live(r)))),
        "u_ac_min_pu": ("min U_ac (pu)", lambda r: float(np.min(_u_live(r)))),
        "p_ael_max_pu": ("max P_AEL (pu)", lambda r: float(np.max(r.signals["p_ael_pu"]))),
        "h2_kg": ("hydrogen (kg)", lambda r: float(r.signals["h2_kg"][-1])),
        "tripped": ("tripped", lambda r: bool(r.tripped)),
    },
}
"""Per case: ``key -> (label, how it is measured on the result)``; the keys are those of the
scenario's ``[paper]`` table."""

CALIBRATION_TARGETS: dict[int, tuple[str, ...]] = {
    1: ("p_dfig_9_pu", "p_ael_9_pu"),  # R, gear ratio (calibrate_turbine), loss c0/c1
    4: ("n_to_e_s",),                  # J_turbine (calibrate_inertia)
}
"""Paper numbers the default parameter set was fitted to (see
:mod:`swse_opt.studies.calibration`): matching them is by construction, not a result."""


def case_metrics(k: int, res: SimulationResult) -> dict[str, float]:
    """Measured quantities of case ``k`` comparable with the paper (``key -> value``)."""
    return {key: fn(res) for key, (_, fn) in METRICS[k].items()}


REALISTIC = {"paper-1p5mw": "realistic-1p5mw", "paper-1p5mw-ael60": "realistic-1p5mw-ael60"}
"""The realistic sets that stand in for the paper sets (``compare_with_paper(sets=REALISTIC)``)."""


def compare_with_paper(t_end: float | None = None,
                       results: Mapping[int, SimulationResult] | None = None,
                       sets: Mapping[str, str] | None = None):
    """Run the five cases and set each measured quantity next to the paper's.

    Parameters
    ----------
    t_end : float, optional
        Shorten every run to at most this many seconds.
    results : mapping int -> SimulationResult, optional
        Already simulated cases (``{1: res1, ...}``); the missing ones are run.
    sets : mapping str -> str, optional
        Run each case on another parameter set: scenario set name -> replacement (e.g.
        :data:`REALISTIC`); the paper's cases were calibrated on the paper sets.

    Returns
    -------
    pandas.DataFrame
        Columns ``case, key, quantity, paper, swse_opt, calibration_target``: ``paper`` is the
        scenario's ``[paper]`` entry (a number, a bool or the paper's wording; "-" when the
        paper gives nothing), ``swse_opt`` the measured value (float or bool; NaN when the run
        does not reach it), ``calibration_target`` True for the numbers the default set was
        fitted to.
    """
    import pandas as pd

    rows = []
    for k in sorted(METRICS):
        sc = load_scenario(f"case{k}")
        res = (results or {}).get(k)
        if res is None:
            pset = (sets or {}).get(sc.params) if sets else None
            res = simulate(pset, sc, t_end=None if t_end is None else min(t_end, sc.t_end))
        for key, value in case_metrics(k, res).items():
            rows.append((k, key, METRICS[k][key][0], sc.paper.get(key, "-"), value,
                         key in CALIBRATION_TARGETS.get(k, ())))
    return pd.DataFrame(rows, columns=["case", "key", "quantity", "paper", "swse_opt",
                                       "calibration_target"])
