"""Results of a schedule run on the scheduling plant: trajectory, totals and violation counts.

:class:`ScheduleResult` holds the per-step columns of a run (:meth:`.scheduler.Scheduler.run`)
and computes its :class:`ScheduleTotals` once (:func:`schedule_totals`, shared with the
in-the-loop result); :func:`count_violations` counts starts, stops and limit violations of an
electrolyzer trajectory; :func:`plot_schedule` draws either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import SystemParams
from .types import fallback_reason

__all__ = ["ScheduleTotals", "ScheduleResult", "count_violations", "schedule_totals",
           "fallback_reasons", "plot_schedule", "plot_title", "interrupted_note"]


def count_violations(limits, p_ael_pu, ael_on, p0_pu: float = 0.0, on0: bool = False,
                     tol: float = 1e-9) -> dict:
    """Count starts, stops and limit violations of an electrolyzer trajectory.

    Parameters
    ----------
    limits : swse_opt.scheduling.problem.Limits
    p_ael_pu : array_like
        Power per step (pu).
    ael_on : array_like of bool
        On per step.
    p0_pu, on0 : float, bool
        State before the first step.

    Returns
    -------
    dict
        ``starts``, ``stops``, ``trips`` (stops from above the shut-down allowance),
        ``ramp_violations`` (on-to-on changes above ``ramp dt``, starts above the start-up
        allowance, and trips: a trip is an instantaneous ramp-down), ``range_violations`` (on
        outside ``[P_min, P_max]``, off with p != 0).
    """
    p = np.asarray(p_ael_pu, dtype=float)
    on = np.asarray(ael_on, dtype=bool)
    pp = np.r_[p0_pu if on0 else 0.0, p[:-1]]
    op = np.r_[bool(on0), on[:-1]]
    r = limits.ramp_step_pu
    both = on & op
    start = on & ~op
    stop = ~on & op
    trip = stop & (pp > limits.shutdown_pu + tol)
    ramp = (both & (np.abs(p - pp) > r + tol)) | (start & (p > limits.startup_pu + tol)) | trip
    rng = (on & ((p < limits.p_min_pu - tol) | (p > limits.p_max_pu + tol))) | (~on & (p != 0))
    return {"starts": int(start.sum()), "stops": int(stop.sum()),
            "trips": int(trip.sum()),
            "ramp_violations": int(ramp.sum()), "range_violations": int(rng.sum())}


@dataclass(frozen=True)
class ScheduleTotals:
    """Totals of a schedule run. Energies in MWh and in pu s (pu of P_base times seconds).

    Attributes
    ----------
    h2_kg : float
        Hydrogen produced (kg), Faraday efficiency included.
    energy_ael_mwh : float
        Energy delivered to the electrolyzer (MWh).
    curtailed_pu_s, curtailed_mwh : float
        Energy shed by the pitch (pu s and MWh).
    starts, stops, trips : int
        Electrolyzer starts, stops, and stops from above the shut-down allowance.
    ramp_violations, range_violations, balance_violations, pitch_rate_violations : int
        Steps violating the ramp limit (trips included), the range (eq. 15), the rotor speed
        floor ``omega_B`` at the end of a step, and steps where the pitch rate limit (enforced
        by the plant) kept the pitch from holding ``omega_C``.
    fallbacks, infeasible_instants : int
        Steps answered by the fallback, and infeasible instants: the plan's first step needed
        slack (``"infeasible-soft"``) or no setpoint met every limit (``"infeasible-safe"``).
    bound_h2_kg, bound_pct : float
        Clairvoyant (valid upper) bound (kg) and hydrogen as % of it (NaN when not computed).
    offline_h2_kg, pct_of_offline : float
        Offline optimum (:func:`~.offline.offline_optimum`, a local optimum with perfect
        foresight) of the same wind and initial state (kg), and hydrogen as % of it (NaN when
        not computed).
    solve_time_median_s, solve_time_p95_s : float
        Solve-time statistics (s).
    n_steps : int
    fallback_reasons : tuple of (str, int)
        Why the fallbacks happened (:func:`~.types.fallback_reason`) and how often, most
        frequent first.
    """

    h2_kg: float
    energy_ael_mwh: float
    curtailed_pu_s: float
    curtailed_mwh: float
    starts: int
    stops: int
    trips: int
    ramp_violations: int
    range_violations: int
    balance_violations: int
    pitch_rate_violations: int
    fallbacks: int
    infeasible_instants: int
    bound_h2_kg: float
    bound_pct: float
    offline_h2_kg: float
    pct_of_offline: float
    solve_time_median_s: float
    solve_time_p95_s: float
    n_steps: int
    fallback_reasons: tuple = ()


def fallback_reasons(status, message) -> tuple[tuple[str, int], ...]:
    """``(reason, count)`` of the steps with status ``"fallback"``, most frequent first."""
    counts: dict[str, int] = {}
    for st, msg in zip(np.asarray(status).astype(str), message, strict=True):
        if st == "fallback":
            r = fallback_reason(str(msg))
            counts[r] = counts.get(r, 0) + 1
    return tuple(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def schedule_totals(params: SystemParams, limits, dt_s: float, p_ael_pu, ael_on, status,
                    message, solve_time_s, h2_kg: float, energy_ael_mwh: float,
                    curtailed_pu_s: float, balance_violations: int, pitch_rate_violations: int,
                    bound=None, p0_pu: float = 0.0, on0: bool = False, offline=None
                    ) -> ScheduleTotals:
    """:class:`ScheduleTotals` of a run from its per-step setpoints and the plant's totals.

    Parameters
    ----------
    p_ael_pu, ael_on, status, message, solve_time_s : array_like
        Per scheduler step: power (pu), on, status, message, solve time (s).
    h2_kg, energy_ael_mwh, curtailed_pu_s : float
        What the plant made, received and shed.
    balance_violations, pitch_rate_violations : int
    bound : BoundResult, optional
    p0_pu, on0 : float, bool
        State before the first step.
    offline : OfflineResult, optional
        The offline optimum of the same wind and initial state.
    """
    v = count_violations(limits, p_ael_pu, ael_on, p0_pu, on0)
    st = np.asarray(status).astype(str)
    ts = np.asarray(solve_time_s, dtype=float)
    b = float(bound.h2_kg) if bound is not None else float("nan")
    off = float(offline.h2_kg) if offline is not None else float("nan")
    return ScheduleTotals(
        h2_kg=float(h2_kg), energy_ael_mwh=float(energy_ael_mwh),
        curtailed_pu_s=float(curtailed_pu_s),
        curtailed_mwh=float(curtailed_pu_s) * params.P_base / 3.6e9, starts=v["starts"],
        stops=v["stops"], trips=v["trips"], ramp_violations=v["ramp_violations"],
        range_violations=v["range_violations"], balance_violations=int(balance_violations),
        pitch_rate_violations=int(pitch_rate_violations),
        fallbacks=int(np.sum(st == "fallback")),
        infeasible_instants=int(np.sum((st == "infeasible-safe") | (st == "infeasible-soft"))),
        bound_h2_kg=b, bound_pct=100.0 * h2_kg / b if b > 0 else float("nan"),
        offline_h2_kg=off, pct_of_offline=100.0 * h2_kg / off if off > 0 else float("nan"),
        solve_time_median_s=float(np.median(ts)) if ts.size else float("nan"),
        solve_time_p95_s=float(np.percentile(ts, 95)) if ts.size else float("nan"),
        n_steps=int(st.size), fallback_reasons=fallback_reasons(st, list(message)))


def plot_schedule(fig, title: str, params: SystemParams, limits, wind: tuple, powers: dict,
                  speed: tuple, h2: tuple):
    """Four panels against time: wind, powers, rotor speed (with its limits), hydrogen.

    ``wind``, ``speed``, ``h2``: ``(t_s, values)``; ``powers``: ``label -> (t_s, pu, step)``
    (``step=True`` draws a zero-order hold). Uses :class:`matplotlib.figure.Figure` directly
    (no pyplot state), so it works with any backend, Agg included.
    """
    from matplotlib.figure import Figure

    fig = fig if fig is not None else Figure(figsize=(8.0, 8.0), layout="constrained")
    ax = fig.subplots(4, 1, sharex=True)
    ax[0].plot(*wind, lw=0.8)
    ax[0].set_ylabel("wind (m/s)")
    ax[0].set_title(title, fontsize="medium")
    for label, (t, y, step) in powers.items():
        if step:
            ax[1].step(t, y, where="post", label=label, lw=0.9)
        else:
            ax[1].plot(t, y, label=label, lw=0.8)
    ax[1].axhline(limits.p_min_pu, color="0.6", ls=":", lw=0.7)
    ax[1].set_ylabel("power (pu)")
    ax[1].legend(loc="upper right", fontsize="small")
    ax[2].plot(*speed, lw=0.9)
    for w in (params.turbine.omega_B, params.turbine.omega_C):
        ax[2].axhline(w, color="0.6", ls=":", lw=0.7)
    ax[2].set_ylabel("speed (pu)")
    ax[3].plot(*h2, lw=0.9)
    ax[3].set_ylabel("H2 (kg)")
    ax[3].set_xlabel("time (s)")
    return fig


def interrupted_note(complete: bool, t_s, dt_s: float) -> str | None:
    """The comment line of an interrupted schedule run (time after its last step), or None."""
    if complete:
        return None
    t = np.asarray(t_s, dtype=float)
    return f"incomplete: interrupted at t = {float(t[-1]) + dt_s if t.size else 0.0:.4f} s"


def plot_title(scheduler: str, totals: ScheduleTotals) -> str:
    """``"<scheduler>: <h2> kg H2 (<pct> % of the clairvoyant bound)"``."""
    title = f"{scheduler}: {totals.h2_kg:.3f} kg H2"
    if np.isfinite(totals.bound_pct):
        title += f" ({totals.bound_pct:.2f} % of the clairvoyant bound)"
    return title


class ScheduleResult:
    """Trajectory of a scheduler on the scheduling plant, with totals.

    Attributes
    ----------
    scheduler : str
        Scheduler name.
    dt_s : float
    columns : dict of numpy.ndarray
        Per step (row k: the step [t_k, t_k + dt)): ``t_s``, ``v_wind_mps``, ``p_ael_pu``,
        ``p_dfig_pu``, ``omega_pu`` (measured at t_k), ``omega_end_pu``, ``beta_deg``,
        ``ael_on``, ``h2_kg`` (cumulative at the end of the step), ``curtailed_pu_s``,
        ``status``, ``message``, ``solve_time_s``.
    limits : Limits
    bound : BoundResult or None
        The clairvoyant bound of the same wind and initial state.
    offline : OfflineResult or None
        The offline optimum of the same wind and initial state.
    complete : bool
        False when the run was interrupted (Ctrl-C): the columns hold the steps done.
    """

    COLUMNS = ("t_s", "v_wind_mps", "p_ael_pu", "p_dfig_pu", "omega_pu", "beta_deg", "ael_on",
               "h2_kg", "status", "solve_time_s")

    def __init__(self, scheduler: str, params: SystemParams, dt_s: float, columns: dict,
                 limits, p0_pu: float = 0.0, on0: bool = False, bound=None, offline=None,
                 complete: bool = True):
        self.complete = bool(complete)
        self.scheduler = scheduler
        self.params = params
        self.dt_s = float(dt_s)
        self.columns = {k: np.asarray(v) for k, v in columns.items()}
        self.limits = limits
        self.p0_pu, self.on0 = p0_pu, on0
        self.bound = bound
        self.offline = offline
        self._totals = None

    def __len__(self) -> int:
        return int(self.columns["t_s"].size)

    @property
    def totals(self) -> ScheduleTotals:
        """:class:`ScheduleTotals` (computed once)."""
        if self._totals is None:
            self._totals = self._compute_totals()
        return self._totals

    def _compute_totals(self) -> ScheduleTotals:
        c, dt, P = self.columns, self.dt_s, self.params.P_base
        return schedule_totals(
            self.params, self.limits, dt, c["p_ael_pu"], c["ael_on"], c["status"], c["message"],
            c["solve_time_s"], float(c["h2_kg"][-1]) if len(self) else 0.0,
            float(np.sum(c["p_ael_pu"]) * dt * P / 3.6e9), float(np.sum(c["curtailed_pu_s"])),
            int(np.sum((c["omega_end_pu"] < self.params.turbine.omega_B - 1e-6)
                       & np.asarray(c["ael_on"], dtype=bool))),
            int(np.sum(~np.asarray(c["pitch_rate_ok"], dtype=bool))), self.bound, self.p0_pu,
            self.on0, self.offline)

    def to_pandas(self):
        """DataFrame with the columns ``COLUMNS`` first, then the others."""
        import pandas as pd

        rest = [k for k in self.columns if k not in self.COLUMNS]
        return pd.DataFrame({k: self.columns[k] for k in (*self.COLUMNS, *rest)})

    @property
    def incomplete_note(self) -> str | None:
        """``"incomplete: interrupted at t = ... s"`` for an interrupted run, else None."""
        return interrupted_note(self.complete, self.columns["t_s"], self.dt_s)

    def to_csv(self, path):
        """Write :meth:`to_pandas` to ``path`` (CSV, no index; an interrupted run starts with
        a line ``# incomplete: ...``); returns the path."""
        from ..outputs import write_table

        return write_table(self.to_pandas(), path, self.incomplete_note, fmt="csv")

    def plot(self, fig=None):
        """Wind, powers, speed and cumulative hydrogen against time (:func:`plot_schedule`)."""
        c = self.columns
        t = c["t_s"]
        return plot_schedule(fig, plot_title(self.scheduler, self.totals), self.params,
                             self.limits, (t, c["v_wind_mps"]),
                             {"p_ael": (t, c["p_ael_pu"], True), "p_dfig": (t, c["p_dfig_pu"], True)},
                             (t, c["omega_pu"]), (t + self.dt_s, c["h2_kg"]))

    def __repr__(self) -> str:
        t = self.totals
        return (f"ScheduleResult({self.scheduler!r}, {len(self)} steps of {self.dt_s:g} s, "
                f"h2={t.h2_kg:.4g} kg, bound_pct={t.bound_pct:.4g})")
