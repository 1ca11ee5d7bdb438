"""Hourly aggregates of the annual engine, the year's degradation and :class:`AnnualResult`.

Energies are electrolyzer-side unless named otherwise:

* ``e_wind_kwh``: what the turbine delivers at its terminals before the electrolyzer chain when
  it tracks its MPPT curve, the toolkit's steady power curve
  (:func:`swse_opt.power_curve_fit.model_power_curve`) at each second's wind, 0 while parked
  above the cut-out;
* ``e_avail_kwh``: the same after the chain losses (the availability table's ``p_avail``:
  eq. 15's ``P_W^MPPT``), the most the electrolyzer could receive;
* ``e_ael_kwh``: what it received; ``e_shaft_kwh``: what the DFIG drew from the shaft for it;
  ``e_pitch_kwh``: what the pitch shed (the plant's ``curtailed_pu_s``); ``e_standby_kwh``: the
  hot-standby draw (shaft side);
* ``curt_<cause>_kwh``: ``e_avail`` not received, by cause, for every second: off with the
  steady available power below the minimum load (``min_load``), off after a trip until the
  restart (``trips``), off otherwise (restart and minimum off times, a refused start:
  ``stopped``), on above the rated power (``full``), on below the available power with the
  power at the ramp-up limit (``ramp``), held by the warm-up limit of a cold stack
  (``warmup``), or lowered by the scheduler's reserve and bridge rules (``reserve``);
* ``e_rotor_kwh = e_avail - e_ael - sum(curt)``: the rest, the rotor's kinetic energy and its
  lag behind the steady MPPT (negative where the electrolyzer drew from the rotor).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..outputs import write_table
from .degradation import degradation_summary, eol_rise_V, start_rise_V
from .thermal import StackModel

#: Curtailment causes (electrolyzer-side energy the steady MPPT would have delivered).
CAUSES = ("ramp", "min_load", "full", "stopped", "trips", "warmup", "reserve")

__all__ = ["CAUSES", "HOURLY_COLUMNS", "SUM_COLUMNS", "hourly_from_trace", "hourly_from_sums",
           "trace_sums", "combine", "AnnualResult",
           "summary_lines", "WEAR_WARNING_YEARS"]

HOURLY_COLUMNS = ("v_hub_mps", "e_wind_kwh", "e_avail_kwh", "e_ael_kwh", "e_shaft_kwh",
                  "e_pitch_kwh", "e_standby_kwh", "h2_kg", "starts", "stops", "trips",
                  "cold_starts", "hours_on", "hours_hot", "hours_standby", "hours_cold",
                  "T_stack_C", "T_stack_max_C", "u_cell_V",
                  *(f"curt_{c}_kwh" for c in CAUSES), "e_rotor_kwh", "du_mV")


def _per_hour(x, reduce="sum"):
    a = np.asarray(x, dtype=float).reshape(-1, 3600)
    return a.sum(axis=1) if reduce == "sum" else (a.mean(axis=1) if reduce == "mean"
                                                  else a.max(axis=1))


#: Hourly sums of the 1-s records (one value per hour each) from which
#: :func:`hourly_from_sums` builds the hourly columns: the 1-s wind, the DFIG terminal power,
#: the available, electrolyzer, shaft (while on), pitch and standby powers (pu s), hydrogen
#: (kg), event counts, seconds on / in standby / off and cold, the stack temperature (degC s)
#: and its maximum, the power while on and voltage x power while on, and the curtailment by
#: cause (pu s, :data:`CAUSES` order).
SUM_COLUMNS = ("v", "term", "pot", "p", "shaft_on", "pitch", "standby", "h2", "starts", "stops",
               "trips", "cold_starts", "on", "sb", "cold", "T", "T_max", "p_on", "up_on",
               *(f"curt_{c}" for c in CAUSES))


def trace_sums(rec, on, sb, cause, short, full, ev_start, ev_stop, ev_trip, ev_cold,
               th) -> dict:
    """Hourly sums (:data:`SUM_COLUMNS`) of 1-s chunk records (numpy's pairwise sums)."""
    out = {"v": _per_hour(rec["v"]), "term": _per_hour(rec["term"]),
           "pot": _per_hour(rec["pot"]), "p": _per_hour(rec["p"]),
           "shaft_on": _per_hour(rec["shaft"] * on), "pitch": _per_hour(rec["pitch"]),
           "standby": _per_hour(rec["standby"]), "h2": _per_hour(rec["h2"]),
           "starts": _per_hour(ev_start), "stops": _per_hour(ev_stop),
           "trips": _per_hour(ev_trip), "cold_starts": _per_hour(ev_cold),
           "on": _per_hour(on), "sb": _per_hour(sb),
           "cold": _per_hour((~on) & (~sb) & (rec["T"] < th.T_hot_C)),
           "T": _per_hour(rec["T"]), "T_max": _per_hour(rec["T"], "max"),
           "p_on": _per_hour(rec["p"] * on), "up_on": _per_hour(rec["u"] * rec["p"] * on)}
    for i, c in enumerate(CAUSES):
        out[f"curt_{c}"] = _per_hour(np.where(cause == i, short, 0.0)
                                     + (full if c == "full" else 0.0))
    return out


def hourly_from_sums(sums: dict, P_base_W: float) -> dict:
    """Hourly aggregates (:data:`HOURLY_COLUMNS` except ``du_mV``) of the hourly sums
    ``sums`` (:data:`SUM_COLUMNS`, pu s of ``P_base_W`` for the powers, counts, seconds)."""
    kwh = P_base_W / 3.6e6          # pu s -> kWh
    s = sums
    out = {"v_hub_mps": s["v"] / 3600.0,
           "e_wind_kwh": kwh * s["term"], "e_avail_kwh": kwh * s["pot"],
           "e_ael_kwh": kwh * s["p"], "e_shaft_kwh": kwh * s["shaft_on"],
           "e_pitch_kwh": kwh * s["pitch"], "e_standby_kwh": kwh * s["standby"],
           "h2_kg": np.asarray(s["h2"], dtype=float),
           "starts": s["starts"], "stops": s["stops"], "trips": s["trips"],
           "cold_starts": s["cold_starts"], "hours_on": s["on"] / 3600.0}
    out["hours_standby"] = s["sb"] / 3600.0
    out["hours_cold"] = s["cold"] / 3600.0
    out["hours_hot"] = 1.0 - out["hours_standby"] - out["hours_cold"]
    out["T_stack_C"] = s["T"] / 3600.0
    out["T_stack_max_C"] = np.asarray(s["T_max"], dtype=float)
    pw, uw = s["p_on"], s["up_on"]
    with np.errstate(invalid="ignore", divide="ignore"):
        out["u_cell_V"] = np.where(pw > 0, uw / np.where(pw > 0, pw, 1.0), np.nan)
    total = np.zeros_like(out["e_avail_kwh"])
    for c in CAUSES:
        out[f"curt_{c}_kwh"] = kwh * s[f"curt_{c}"]
        total += out[f"curt_{c}_kwh"]
    out["e_rotor_kwh"] = out["e_avail_kwh"] - out["e_ael_kwh"] - total
    return out


def hourly_from_trace(rec, on, sb, cause, short, full, ev_start, ev_stop, ev_trip, ev_cold,
                      th, P_base_W: float) -> dict:
    """Hourly aggregates (:data:`HOURLY_COLUMNS` except ``du_mV``) of 1-s chunk records."""
    return hourly_from_sums(trace_sums(rec, on, sb, cause, short, full, ev_start, ev_stop,
                                       ev_trip, ev_cold, th), P_base_W)


def _u_bol(cfg) -> float:
    sm = StackModel(cfg.params, cfg.thermal)
    e = cfg.params.electrolyzer
    return float(sm.cell_voltage_V(sm.current_A(e.P_rated, cfg.thermal.T_set_C),
                                   cfg.thermal.T_set_C))


def combine(cfg, wy, chunks, start_hour: int = 0) -> tuple[pd.DataFrame, dict]:
    """Hourly DataFrame of all chunks with the year's degradation applied, and the degradation
    bookkeeping (``fatigue_pu``, ``replacements``, ``u_bol_V``)."""
    cols = {k: np.concatenate([np.asarray(c["hourly"][k], dtype=float) for c in chunks])
            for k in chunks[0]["hourly"]}
    n = cols["h2_kg"].size
    deg = cfg.degradation
    du_h = deg.r_op_V_per_h * cols["hours_on"] + start_rise_V(deg, cols["starts"],
                                                              cols["cold_starts"])
    fatigue = 0.0
    for c in chunks:
        last = c["first_hour"] - start_hour + c["hours"] - 1
        du_h[last] += deg.r_fat_V_per_pu * c["fatigue_pu"]
        fatigue += c["fatigue_pu"]
    u_bol = _u_bol(cfg)
    eol = eol_rise_V(u_bol, deg.eol_efficiency_loss)
    acc_h = np.empty(n)         # the stack's rise at each hour (V), du0 for the first stack
    acc, repl = deg.du0_V, 0
    for h in range(n):
        acc_h[h] = acc
        acc += du_h[h]
        if acc >= eol:          # end of life: the stack is replaced at the end of the hour
            repl += 1
            acc = 0.0
    du = acc_h - deg.du0_V      # the loop ran with du0: the correction to apply
    u = cols["u_cell_V"]
    scale = np.where(np.isfinite(u) & (u > 0), u / np.where(u > 0, u + du, 1.0), 1.0)
    cols["h2_kg"] = cols["h2_kg"] * scale
    cols["u_cell_V"] = u + du
    cols["du_mV"] = 1e3 * acc_h
    extra = [k for k in cols if k not in HOURLY_COLUMNS]      # a plant's own columns, kept
    df = pd.DataFrame({k: cols[k] for k in (*HOURLY_COLUMNS, *extra)},
                      index=wy.time[start_hour:start_hour + n])
    df.index.name = "time"
    return df, {"fatigue_pu": fatigue, "replacements": repl, "u_bol_V": u_bol}


@dataclass
class AnnualResult:
    """Result of :func:`swse_opt.annual.run_annual`.

    Attributes
    ----------
    hourly : pandas.DataFrame
        One row per hour (:data:`HOURLY_COLUMNS`, see the module docstring for the energies).
    summary : dict
        Totals: ``h2_kg``, ``e_wind_kwh``, ``e_avail_kwh``, ``e_ael_kwh``, ``curtailment_kwh``
        (dict by cause), ``e_rotor_kwh``, ``starts``, ``stops``, ``trips``, ``cold_starts``,
        ``hours``, ``hours_on``, ``hours_hot``, ``hours_standby``, ``hours_cold``,
        ``full_load_hours`` (``e_ael / P_rated``), ``specific_energy_kwh_per_kg``, the
        degradation (``du_mV``, ``du_mV_per_year``, ``degradation_uV_per_h``,
        ``stack_life_years``, ``stack_replacements``, ``eol_rise_mV``), ``T_stack_mean_C``,
        ``scheduler``, ``params``, ``wind``, ``wall_s``.
    detail : pandas.DataFrame or None
        1-s trace of the ``detail_day`` (columns ``t_s, v, p, pot, term, T, u, I, h2, shaft,
        pitch, standby, cool, omega, on, standby_on, cause, start, stop, trip``).
    """

    hourly: pd.DataFrame
    summary: dict
    detail: pd.DataFrame | None = None

    @classmethod
    def from_chunks(cls, cfg, wy, combined, chunks, wall_s, detail=None) -> AnnualResult:
        """The result of a run: the hourly table and degradation book ``combined`` (of
        :func:`combine`) of ``chunks``, summarised, with the run's configuration, wind year and
        wall time (s)."""
        df, book = combined
        s = df.sum(numeric_only=True)
        hours = float(len(df))
        curt = {c: float(s[f"curt_{c}_kwh"]) for c in CAUSES}
        deg = degradation_summary(cfg.degradation, float(s["hours_on"]), int(s["starts"]),
                                  book["fatigue_pu"], hours, book["u_bol_V"],
                                  int(s["cold_starts"]))
        p_rated_kw = cfg.params.electrolyzer.P_rated / 1e3
        summ = {"h2_kg": float(s["h2_kg"]), "e_wind_kwh": float(s["e_wind_kwh"]),
                "e_avail_kwh": float(s["e_avail_kwh"]), "e_ael_kwh": float(s["e_ael_kwh"]),
                "e_shaft_kwh": float(s["e_shaft_kwh"]), "e_pitch_kwh": float(s["e_pitch_kwh"]),
                "e_standby_kwh": float(s["e_standby_kwh"]), "curtailment_kwh": curt,
                "e_rotor_kwh": float(s["e_rotor_kwh"]), "starts": int(s["starts"]),
                "stops": int(s["stops"]), "trips": int(s["trips"]),
                "cold_starts": int(s["cold_starts"]), "hours": hours,
                "hours_on": float(s["hours_on"]), "hours_hot": float(s["hours_hot"]),
                "hours_standby": float(s["hours_standby"]),
                "hours_cold": float(s["hours_cold"]),
                "full_load_hours": float(s["e_ael_kwh"]) / p_rated_kw,
                "specific_energy_kwh_per_kg": float(s["e_ael_kwh"] / s["h2_kg"])
                if s["h2_kg"] > 0 else float("nan"),
                "T_stack_mean_C": float(df["T_stack_C"].mean()),
                **deg, "stack_replacements": int(book["replacements"]),
                "fatigue_pu": float(book["fatigue_pu"]),
                "scheduler": cfg.scheduler, "params": cfg.params.name, "wind": wy.source,
                "standby": bool(cfg.standby), "chunks": len(chunks),
                "chunk_hours": cfg.chunk_hours, "warmup_s": cfg.warmup_s,
                "wall_s": float(wall_s),
                "chunk_wall_s": float(sum(c["wall_s"] for c in chunks))}
        det = None if detail is None else pd.DataFrame(detail)
        return cls(df, summ, det)

    def monthly(self) -> pd.DataFrame:
        """Monthly sums of the energies, hydrogen and counts (means of the temperatures)."""
        df = self.hourly
        mean_cols = ["v_hub_mps", "T_stack_C", "u_cell_V"]
        sums = df.drop(columns=mean_cols + ["T_stack_max_C", "du_mV"]).resample("MS").sum()
        means = df[mean_cols].resample("MS").mean()
        return sums.join(means)

    def write(self, path) -> None:
        """Write the hourly table (``.parquet`` or ``.csv``,
        :func:`swse_opt.outputs.write_table`)."""

        write_table(self.hourly.reset_index(), path, f"swse-opt annual: {self.summary['scheduler']} on "
                    f"{self.summary['params']}, {self.summary['hours']:g} h", what="--out")


WEAR_WARNING_YEARS = 1.0
"""Projected stack life (years) below which :func:`summary_lines` adds a warning: a stack that
wears out within its first year is replaced every year or more often, which is the case of free
starts on a gusty site (tens of thousands of start-stop cycles a year)."""


def summary_lines(res: AnnualResult) -> list[str]:
    """Human-readable summary of an :class:`AnnualResult`; a ``warning`` line when the
    projected stack life is below :data:`WEAR_WARNING_YEARS`."""
    s = res.summary
    c = s["curtailment_kwh"]
    curt = ", ".join(f"{k} {v / 1e3:.1f}" for k, v in c.items())
    lines = [f"run            {s['scheduler']} on {s['params']}, {s['hours']:g} h in "
            f"{s['chunks']} chunk(s), wall {s['wall_s']:.1f} s",
            f"hydrogen       {s['h2_kg']:.1f} kg, {s['specific_energy_kwh_per_kg']:.2f} kWh/kg "
            "at the stack",
            f"energy         wind {s['e_wind_kwh'] / 1e3:.1f} MWh at the DFIG terminals, "
            f"available {s['e_avail_kwh'] / 1e3:.1f} MWh, electrolyzer "
            f"{s['e_ael_kwh'] / 1e3:.1f} MWh ({s['full_load_hours']:.0f} full-load h)",
            f"curtailed      (MWh) {curt}; rotor/dynamics {s['e_rotor_kwh'] / 1e3:.1f}",
            f"starts         {s['starts']} ({s['cold_starts']} cold), {s['stops']} stops, "
            f"{s['trips']} trips",
            f"stack          hot {s['hours_hot']:.0f} h, standby {s['hours_standby']:.0f} h, "
            f"cold {s['hours_cold']:.0f} h, mean {s['T_stack_mean_C']:.1f} degC",
            f"degradation    {s['du_mV']:.3f} mV ({s['du_mV_per_year']:.1f} mV/yr), stack life "
            f"{s['stack_life_years']:.2f} yr, {s['stack_replacements']} replacement(s)"]
    if s["stack_life_years"] < WEAR_WARNING_YEARS:
        per_year = s["starts"] * 8760.0 / s["hours"]
        lines.append(f"warning        the stack wears out in {s['stack_life_years']:.2f} yr at "
                     f"{per_year:.0f} starts a year: price the starts (--start-cost-kg HOT,COLD "
                     "with --standby; docs: A year, 'Starts and their price')")
    return lines
