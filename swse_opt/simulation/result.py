"""Result objects of closed-loop simulations."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Event", "SimulationResult", "EVENT_KINDS"]

EVENT_KINDS = ("mode", "trip", "ael_on", "ael_off", "limit", "cut_out", "cut_in", "shutdown",
               "restart")

PANDAS_COLUMNS = ["t_s", "v_wind_mps", "omega_pu", "beta_deg", "p_mech_pu", "p_mppt_pu",
                  "p_dfig_pu", "p_ael_pu", "u_ac_pu", "f_hz", "mode", "h2_kg"]


@dataclass(frozen=True)
class Event:
    """A supervisory event.

    Attributes
    ----------
    t_s : float
        Time (s).
    kind : str
        One of ``mode``, ``trip``, ``ael_on``, ``ael_off``, ``limit``, and the wind
        envelope's ``cut_out``, ``cut_in``, ``shutdown``, ``restart``
        (:mod:`swse_opt.simulation.supervisor`).
    detail : str
        E.g. ``N->E``, ``overvoltage``, ``omega_max``; a reason may follow after ``:``.
    """

    t_s: float
    kind: str
    detail: str

    def __post_init__(self):
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"event kind {self.kind!r} is not one of {EVENT_KINDS}")


@dataclass(frozen=True)
class SimulationResult:
    """Sampled trajectory of a closed-loop run.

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

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def events_of(self, kind: str) -> list:
        """Events of one kind."""
        return [e for e in self.events if e.kind == kind]

    @property
    def tripped(self) -> bool:
        """Whether a protection trip (blackout) happened."""
        return bool(self.events_of("trip"))

    def to_pandas(self):
        """DataFrame with ``t_s, v_wind_mps, omega_pu, beta_deg, p_mech_pu, p_mppt_pu,
        p_dfig_pu, p_ael_pu, u_ac_pu, f_hz, mode, h2_kg`` then every other signal."""
        import pandas as pd

        s = self.signals
        cols = {"t_s": self.t_s, "v_wind_mps": s["v_wind_mps"], "omega_pu": s["omega_pu"],
                "beta_deg": s["beta"], "p_mech_pu": s["p_mech_pu"], "p_mppt_pu": s["p_mppt_pu"],
                "p_dfig_pu": s["p_dfig_pu"], "p_ael_pu": s["p_ael_pu"], "u_ac_pu": s["u_ac_pu"],
                "f_hz": s["f_hz"], "mode": self.mode, "h2_kg": s["h2_kg"]}
        rest = {k: v for k, v in s.items() if k not in cols and k != "beta"}
        return pd.DataFrame({**cols, **rest})

    def to_csv(self, path) -> None:
        """Write :meth:`to_pandas` as CSV."""
        self.to_pandas().to_csv(path, index=False)

    def events_to_pandas(self):
        """Events as a DataFrame with columns ``t_s, kind, detail``."""
        import pandas as pd

        return pd.DataFrame([(e.t_s, e.kind, e.detail) for e in self.events],
                            columns=["t_s", "kind", "detail"])

    def summary(self) -> dict:
        """Key numbers: min/max U_ac (pu, while energised), energies (MWh), hydrogen (kg)."""
        s = self.signals
        live = s["u_ac_pu"] > 0
        u = s["u_ac_pu"][live] if live.any() else np.array([np.nan])
        dt = np.diff(self.t_s)
        p_base_mw = 1e-6 * self.p_base_w

        def energy(sig):
            v = s[sig]
            return float(np.sum(0.5 * (v[1:] + v[:-1]) * dt)) * p_base_mw / 3600.0

        return {"t_end_s": float(self.t_s[-1]), "u_ac_min_pu": float(np.min(u)),
                "u_ac_max_pu": float(np.max(u)), "f_min_hz": float(np.min(s["f_hz"])),
                "f_max_hz": float(np.max(s["f_hz"])), "e_dfig_mwh": energy("p_dfig_pu"),
                "e_ael_mwh": energy("p_ael_pu"), "h2_kg": float(s["h2_kg"][-1]),
                "mode_changes": len(self.events_of("mode")), "tripped": self.tripped}

    def plot(self, fig=None):
        """Paper-style panel: wind; P_m, P_MPPT, P_DFIG, P_AEL; omega; beta; U_ac; f; mode."""
        from ..plotting import plot_simulation

        return plot_simulation(self, fig)
