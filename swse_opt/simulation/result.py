"""Result objects of closed-loop simulations, and the columns they write."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..outputs import write_table

__all__ = ["Event", "SimulationResult", "EVENT_KINDS", "PANDAS_COLUMNS", "COLUMN_UNITS",
           "UNIT_SUFFIX", "unit_column_name"]

EVENT_KINDS = ("mode", "trip", "ael_on", "ael_off", "limit", "interrupted", "cut_out", "cut_in",
               "shutdown", "restart", "idle")

#: The documented columns written by default, in order (``docs/outputs.md``).
PANDAS_COLUMNS = ["t_s", "v_wind_mps", "omega_pu", "beta_deg", "p_mech_pu", "p_mppt_pu",
                  "p_dfig_pu", "p_ael_pu", "u_ac_pu", "f_hz", "mode", "h2_kg"]

#: Units of the default columns.
COLUMN_UNITS = {"t_s": "s", "v_wind_mps": "m/s", "omega_pu": "pu", "beta_deg": "deg",
                "p_mech_pu": "pu", "p_mppt_pu": "pu", "p_dfig_pu": "pu", "p_ael_pu": "pu",
                "u_ac_pu": "pu", "f_hz": "Hz", "mode": "-", "h2_kg": "kg"}

#: Column-name suffix of each unit: an internal signal ``name`` in unit ``u`` is written as
#: ``name_<UNIT_SUFFIX[u]>`` (a dimensionless one keeps its name).
UNIT_SUFFIX = {"s": "s", "m/s": "mps", "deg": "deg", "pu": "pu", "Hz": "hz", "kg": "kg",
               "kg/s": "kg_per_s", "W": "W", "N*m": "Nm", "V": "V", "A": "A",
               "A/m^2": "A_per_m2", "pu*s": "pu_s", "deg/s": "deg_per_s", "-": ""}

#: Units of the supervisor's states (written as ``sup_<name>``).
SUP_UNITS = {"p_ael_ref": "pu", "beta_ext": "deg", "t_last": "s", "t_ael": "s", "ov_t": "s",
             "p_prev": "pu", "v_f": "m/s", "t_stop": "s", "beta_floor": "deg", "t_feather": "s",
             "p_lim": "pu", "p_msc_max": "pu"}


def unit_column_name(name: str, unit: str) -> str:
    """Column name of an internal signal: ``name`` with the suffix of ``unit`` appended, unless
    it already ends with it (``u_dc2`` in V -> ``u_dc2_V``; ``p_dfig_pu`` stays)."""
    suffix = UNIT_SUFFIX.get(unit, unit.replace("/", "_per_").replace("*", "").replace("^", ""))
    if not suffix or name.endswith(f"_{suffix}") or name == suffix:
        return name
    return f"{name}_{suffix}"


@dataclass(frozen=True)
class Event:
    """A supervisory event.

    Attributes
    ----------
    t_s : float
        Time (s).
    kind : str
        One of ``mode``, ``trip``, ``ael_on``, ``ael_off``, ``limit``, the wind envelope's
        ``cut_out``, ``cut_in``, ``shutdown``, ``restart``, and ``idle`` (pitch to idle while
        the electrolyzer is off, and back) (:mod:`swse_opt.simulation.supervisor`).
    detail : str
        E.g. ``N->E``, ``overvoltage``, ``omega_max``; a reason may follow after ``:``.
    """

    t_s: float
    kind: str
    detail: str

    def __post_init__(self):
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"event kind {self.kind!r} is not one of {EVENT_KINDS}")


_TINY_DEG = 1e-12


def _flush_tiny_deg(name: str, v: np.ndarray) -> np.ndarray:
    """``v`` with |x| < 1e-12 deg set to 0 for an angle column (``*_deg``), else ``v``."""
    if name.endswith("_deg") and v.dtype.kind == "f":
        return np.where(np.abs(v) < _TINY_DEG, 0.0, v)
    return v


def _nan_extreme(fun, v: np.ndarray) -> float:
    """``fun`` (np.min / np.max) of the finite samples of ``v``; NaN if there are none."""
    ok = np.isfinite(v)
    return float(fun(v[ok])) if ok.any() else float("nan")


@dataclass(frozen=True)
class SimulationResult:
    """Sampled trajectory of a closed-loop run.

    Written columns (:meth:`to_pandas`, ``swse-opt simulate --out``; ``docs/outputs.md``).
    By default only these, one row per supervisory sample (10 ms by default):

    ============  =====  =====================================================================
    column        unit   meaning
    ============  =====  =====================================================================
    t_s           s      time
    v_wind_mps    m/s    hub-height wind speed
    omega_pu      pu     rotor speed (of the synchronous speed)
    beta_deg      deg    pitch angle, within [pitch_min, pitch_max]
    p_mech_pu     pu     aerodynamic power (of the system base ``p_base_w``)
    p_mppt_pu     pu     MPPT reference power at the present speed
    p_dfig_pu     pu     DFIG electrical output power
    p_ael_pu      pu     electrolyzer stack power
    u_ac_pu       pu     AC bus voltage (0 after a trip)
    f_hz          Hz     bus frequency
    mode          -      supervisory mode, ``N`` or ``E``
    h2_kg         kg     hydrogen produced since t = 0
    ============  =====  =====================================================================

    ``columns="all"`` adds every other state, output and supervisor state (``sup_*``), each
    named with its unit suffix (:func:`unit_column_name`, :data:`UNIT_SUFFIX`: ``u_dc2_V``,
    ``i_L1_A``, ``P_m_W``; a dimensionless one keeps its name).

    Attributes
    ----------
    t_s : ndarray
        Sample times (s).
    signals : dict of ndarray
        Every state and output by name (units in ``units``), plus ``v_wind_mps``.
    units : dict
        Unit of every signal.
    mode : ndarray of str
        ``"N"``/``"E"`` per sample.
    events : list of Event
    params_name, scenario_name : str
    success : bool
        False when the integrator failed (the result then ends at the failure).
    message : str
    wall_time_s : float
        Wall-clock time of the integration (s).
    p_base_w : float
        System power base (W) of the ``*_pu`` signals.
    complete : bool
        False when the run was interrupted (Ctrl-C) before its end time; the result holds what
        was simulated and an ``interrupted`` event.
    """

    t_s: np.ndarray
    signals: dict
    units: dict
    mode: np.ndarray
    events: list = field(default_factory=list)
    params_name: str = ""
    scenario_name: str = ""
    success: bool = True
    message: str = ""
    wall_time_s: float = float("nan")
    p_base_w: float = float("nan")
    complete: bool = True

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def events_of(self, kind: str) -> list:
        """Events of one kind."""
        return [e for e in self.events if e.kind == kind]

    @property
    def tripped(self) -> bool:
        """Whether a protection trip (blackout) happened."""
        return bool(self.events_of("trip"))

    def column_names(self) -> list[str]:
        """Every column :meth:`to_pandas` can write: :data:`PANDAS_COLUMNS`, then the others."""
        return [*PANDAS_COLUMNS, *self._internal_columns()]

    def _internal_columns(self) -> dict:
        """Other signals by unit-suffixed column name (aliases of a default column dropped)."""
        s = self.signals
        default = self._default_columns()
        out = {}
        for key, val in s.items():
            if key == "beta":
                continue
            col = unit_column_name(key, self._unit_of(key))
            if col in default or col in out:
                same = default.get(col, out.get(col))
                if np.array_equal(np.asarray(same), np.asarray(val)):
                    continue
                col = f"{key}_state" + (f"_{col[len(key) + 1:]}" if col != key else "")
            out[col] = val
        return out

    def _unit_of(self, key: str) -> str:
        if key in self.units:
            return self.units[key]
        if key.startswith("sup_"):
            return SUP_UNITS.get(key[4:], "-")
        return "-"

    def _default_columns(self) -> dict:
        s = self.signals
        return {"t_s": self.t_s, "v_wind_mps": s["v_wind_mps"], "omega_pu": s["omega_pu"],
                "beta_deg": s["beta"], "p_mech_pu": s["p_mech_pu"],
                "p_mppt_pu": s["p_mppt_pu"], "p_dfig_pu": s["p_dfig_pu"],
                "p_ael_pu": s["p_ael_pu"], "u_ac_pu": s["u_ac_pu"], "f_hz": s["f_hz"],
                "mode": self.mode, "h2_kg": s["h2_kg"]}

    def decimation_index(self, every_s: float | None) -> np.ndarray:
        """Sample indices kept by ``every_s`` (s): the first sample at or after each multiple
        of ``every_s``; all samples for None or a step not above the sample period."""
        n = len(self.t_s)
        if every_s is None:
            return np.arange(n)
        every_s = float(every_s)
        if not (np.isfinite(every_s) and every_s > 0):
            raise InputError(f"every = {every_s!r}: the decimation step must be a positive "
                             "number of seconds")
        t = self.t_s - self.t_s[0]
        if n < 2 or every_s <= float(t[1] - t[0]) * (1 + 1e-9):
            return np.arange(n)
        marks = np.arange(0.0, t[-1] + 1e-9 * every_s, every_s)
        idx = np.searchsorted(t, marks - 1e-9 * every_s)
        return np.unique(idx[idx < n])

    def to_pandas(self, columns="default", every: float | None = None):
        """DataFrame of the trajectory.

        Parameters
        ----------
        columns : "default", "all" or list of str
            ``"default"``: :data:`PANDAS_COLUMNS` (see the class docstring); ``"all"``: those and
            every other signal under its unit-suffixed name; a list: ``t_s``, then those
            columns, in order (names from :meth:`column_names`). Angles (``*_deg``) below
            1e-12 deg in magnitude are written as 0 (integrator round-off, e.g. subnormals).
        every : float, optional
            Decimation step (s): keep one sample per ``every`` seconds
            (:meth:`decimation_index`).

        Raises
        ------
        InputError
            On an unknown column name or a non-positive ``every``.
        """
        import pandas as pd

        cols = self._default_columns()
        if isinstance(columns, str) and columns not in ("default", "all"):
            columns = [c.strip() for c in columns.split(",") if c.strip()]
        if columns != "default":
            cols.update(self._internal_columns())
        if not isinstance(columns, str):
            unknown = [c for c in columns if c not in cols]
            if unknown:
                raise InputError(f"unknown column {unknown[0]!r}; available: "
                                 f"{', '.join(cols)}")
            # time always comes along: a table without it cannot be read back or plotted
            cols = {c: cols[c] for c in ["t_s", *(c for c in columns if c != "t_s")]}
        idx = self.decimation_index(every)
        return pd.DataFrame({k: _flush_tiny_deg(k, np.asarray(v)[idx]) for k, v in cols.items()})

    @property
    def incomplete_note(self) -> str | None:
        """One line saying why the result ends early (interrupted or failed), or None."""
        if self.complete and self.success:
            return None
        t_end = float(self.t_s[-1])
        if not self.complete:
            return f"incomplete: interrupted at t = {t_end:.4f} s"
        return f"incomplete: {self.message or f'integrator failed at t = {t_end:.4f} s'}"

    def to_file(self, path, columns="default", every: float | None = None,
                fmt: str | None = None):
        """Write :meth:`to_pandas` as CSV or Parquet (by suffix, :func:`swse_opt.outputs.write_table`).

        An incomplete result (:attr:`complete` or :attr:`success` False) is marked by a first
        line ``# incomplete: ...`` in CSV (read with ``pandas.read_csv(path, comment="#")``) or
        the Parquet metadata key ``swse_opt.comment``. ``fmt`` (``"csv"``, ``"parquet"``) forces
        the format whatever the suffix. Returns the path.
        """
        return write_table(self.to_pandas(columns, every), path, self.incomplete_note, fmt=fmt)

    def to_csv(self, path, columns="default", every: float | None = None):
        """Write :meth:`to_pandas` as CSV whatever the suffix of ``path`` (see :meth:`to_file`)."""
        return self.to_file(path, columns, every, fmt="csv")

    def events_to_pandas(self):
        """Events as a DataFrame with columns ``t_s, kind, detail``."""
        import pandas as pd

        return pd.DataFrame([(e.t_s, e.kind, e.detail) for e in self.events],
                            columns=["t_s", "kind", "detail"])

    def summary(self) -> dict:
        """Key numbers: min/max U_ac (pu, while energised), min/max frequency (Hz, while the
        PLL sees a live bus: NaN samples are a dead bus), energies (MWh), hydrogen (kg)."""
        s = self.signals
        live = s["u_ac_pu"] > 0
        u = s["u_ac_pu"][live] if live.any() else np.array([np.nan])
        dt = np.diff(self.t_s)
        p_base_mw = 1e-6 * self.p_base_w

        def energy(sig):
            v = s[sig]
            return float(np.sum(0.5 * (v[1:] + v[:-1]) * dt)) * p_base_mw / 3600.0

        return {"t_end_s": float(self.t_s[-1]), "u_ac_min_pu": float(np.min(u)),
                "u_ac_max_pu": float(np.max(u)), "f_min_hz": _nan_extreme(np.min, s["f_hz"]),
                "f_max_hz": _nan_extreme(np.max, s["f_hz"]), "e_dfig_mwh": energy("p_dfig_pu"),
                "e_ael_mwh": energy("p_ael_pu"), "h2_kg": float(s["h2_kg"][-1]),
                "mode_changes": len(self.events_of("mode")), "tripped": self.tripped}

    def plot(self, fig=None):
        """Paper-style panel: wind; P_m, P_MPPT, P_DFIG, P_AEL; omega; beta; U_ac; f; mode."""
        from ..plotting import plot_simulation

        return plot_simulation(self, fig)
