"""Scenarios: wind, duration, switches and initial condition of a closed-loop run (TOML data).

A scenario file (``models/scenarios/case1.toml`` ...) holds::

    description = "..."
    params = "paper-1p5mw"       # parameter set it runs on: a built-in name, or a TOML file
                                 # (a relative path is relative to this scenario file)
    t_end = 10.0                 # s
    ramp_limit = false           # enforce eq. (8) on the MSC reference
    mode_switching = true        # false blocks the central controller (case 3)
    onoff = "limits"             # the electrolyzer's on/off limits ([electrolyzer.onoff]),
                                 # ramped stops and pitch to idle in the central controller;
                                 # "paper-instant": the paper's instantaneous on/off (override)
    stop_trigger = "paper"       # with the limits: the paper's stop trigger; "reserve" adds
                                 # the central controller's energy-reserve trigger
    [wind]                       # kind = "steps" | "ramps" | "constant" | "stochastic" | "csv"
                                 # (kind = "csv": file = "wind.csv", relative to this file)
    kind = "steps"
    levels = [9.0, 11.0, 9.0]    # m/s
    times = [3.0, 7.0]           # s
    [initial]                    # optional
    p_dfig_pu = 0.1              # start the DFIG power here (default: the steady state)
    [paper]                      # optional: the paper's reported numbers, for comparison tables
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ScenarioError, SwseError
from ..params import _models_dir, resolve_model_file
from ..wind import WindSeries, constant_wind, load_wind_csv, ramp_wind, step_wind, stochastic_wind

__all__ = ["Scenario", "load_scenario", "list_scenarios", "ONOFF", "STOP_TRIGGERS"]

_TOP = {"description", "params", "t_end", "ramp_limit", "mode_switching", "onoff",
        "stop_trigger", "wind", "initial", "paper"}
ONOFF = ("limits", "paper-instant")
"""Values of the scenario key ``onoff``."""
STOP_TRIGGERS = ("paper", "reserve")
"""Values of the scenario key ``stop_trigger``."""
_WIND = {
    "steps": {"kind", "levels", "times", "dt"},
    "ramps": {"kind", "levels", "times", "ramp_s", "dt"},
    "constant": {"kind", "v", "dt"},
    "stochastic": {"kind", "mean", "weibull_k", "weibull_c", "turbulence_class", "hub_height",
                   "seed", "dt", "duration"},
    "csv": {"kind", "file"},
}
_INITIAL = {"p_dfig_pu", "omega_pu", "v_wind"}


@dataclass(frozen=True)
class Scenario:
    """A closed-loop run definition.

    Attributes
    ----------
    name, description : str
    params : str
        Built-in name of the parameter set it runs on, or the path of its TOML file (a relative
        path in the scenario file is resolved against the scenario's folder).
    t_end : float
        Default duration (s).
    ramp_limit, mode_switching : bool
    wind : WindSeries
    onoff : {"limits", "paper-instant"}
        ``"limits"`` (default): the central controller respects ``[electrolyzer.onoff]``
        (minimum on / off and hot-restart time), stops from the shut-down allowance after a
        ramp-down unless the rotor stalls, and pitches the unloaded rotor to idle;
        ``"paper-instant"``: the paper's instantaneous on/off, a named override.
    stop_trigger : {"reserve", "paper"}
        With ``onoff = "limits"``: ``"paper"`` (default) the paper's trigger (MPPT power below
        the minimum load); ``"reserve"`` adds the energy-reserve stop trigger
        (:mod:`swse_opt.simulation.stop_trigger`: the stack steps down at its ramp limit while
        a descent to the shut-down allowance would cost more than the rotor's kinetic energy
        above omega_B).
    initial : dict
        Optional ``p_dfig_pu`` / ``omega_pu`` overrides of the steady initial state.
    paper : dict
        The paper's reported values (free-form, for comparison tables).
    """

    name: str
    description: str
    params: str
    t_end: float
    ramp_limit: bool
    mode_switching: bool
    wind: WindSeries
    initial: dict = field(default_factory=dict)
    paper: dict = field(default_factory=dict)
    source: str = ""
    onoff: str = "limits"
    stop_trigger: str = "paper"
    wind_spec: dict = field(default_factory=dict)

    def wind_for(self, t_end: float) -> WindSeries:
        """The scenario's wind over ``[0, t_end]`` (s).

        Synthetic winds (steps, ramps, constant, stochastic) are regenerated for a longer run
        (a stochastic record with the same seed starts with the same samples); a measured
        series must cover ``t_end``.
        """
        if self.wind.covers(t_end) or not self.wind_spec or self.wind_spec.get("kind") == "csv":
            return self.wind
        spec = dict(self.wind_spec)
        if spec.get("kind") == "stochastic":
            spec["duration"] = t_end
        return _build_wind(spec, Path(self.source).name, t_end, Path(self.source).parent)

    def with_wind(self, wind: WindSeries) -> Scenario:
        """Copy with a measured wind series instead of the scenario's own."""
        from dataclasses import replace

        return replace(self, wind=wind, wind_spec={})


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios."""
    return sorted(p.stem for p in (_models_dir() / "scenarios").glob("*.toml"))


def _err(fname, where, msg):
    return ScenarioError(f"{fname}: {where}: {msg}")


def _build_wind(w: dict, fname: str, t_end: float, base_dir: Path) -> WindSeries:
    kind = w.get("kind")
    if kind not in _WIND:
        raise _err(fname, "[wind] kind", f"{kind!r} is not one of {', '.join(_WIND)}")
    unknown = set(w) - _WIND[kind]
    if unknown:
        raise _err(fname, f"[wind] {sorted(unknown)[0]}", f"unknown key for kind {kind!r}; "
                   f"allowed: {', '.join(sorted(_WIND[kind]))}")
    dt = float(w.get("dt", 0.01))
    try:
        if kind == "steps":
            return step_wind(w["levels"], w["times"], t_end, dt_s=dt)
        if kind == "ramps":
            return ramp_wind(w["levels"], w["times"], w["ramp_s"], t_end, dt_s=dt)
        if kind == "constant":
            return constant_wind(w["v"], t_end)
        if kind == "stochastic":
            return stochastic_wind(
                duration_s=float(w.get("duration", t_end)), dt_s=float(w.get("dt", 0.05)),
                mean_mps=w.get("mean"), weibull_k=float(w.get("weibull_k", 2.0)),
                weibull_c=w.get("weibull_c"),
                turbulence_class=str(w.get("turbulence_class", "A")),
                hub_height_m=float(w.get("hub_height", 80.0)), seed=int(w.get("seed", 0)))
        path = Path(w["file"])
        return load_wind_csv(path if path.is_absolute() else base_dir / path)
    except KeyError as exc:
        raise _err(fname, f"[wind] {exc.args[0]}", f"missing key for kind {kind!r}") from None
    except (TypeError, ValueError) as exc:
        if isinstance(exc, SwseError):
            raise
        raise _err(fname, "[wind]", str(exc)) from None


def _params_ref(value, fname: str, base_dir: Path) -> str:
    """A built-in parameter-set name as is; a file path made relative to the scenario folder."""
    if not isinstance(value, str) or not value.strip():
        raise _err(fname, "params", f"must be a parameter-set name or TOML file, got {value!r}")
    looks_like_file = value.endswith(".toml") or "/" in value or "\\" in value
    if not looks_like_file or Path(value).is_absolute():
        return value
    return str(base_dir / value)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a scenario by built-in name (``"case1"`` ... ``"case5"``) or TOML path.

    Raises
    ------
    ScenarioError
        Naming the file and key on unknown/missing/mistyped entries.
    """
    try:
        path = resolve_model_file(name_or_path, sub="scenarios", kind="scenario",
                                  available=list_scenarios)
    except SwseError as exc:
        raise ScenarioError(str(exc)) from None
    fname = path.name
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{fname}: not valid TOML: {exc}") from None
    unknown = set(raw) - _TOP
    if unknown:
        raise _err(fname, sorted(unknown)[0], f"unknown key; allowed: {', '.join(sorted(_TOP))}")
    for key in ("params", "t_end", "wind"):
        if key not in raw:
            raise _err(fname, key, "missing key")
    t_end = raw["t_end"]
    if isinstance(t_end, bool) or not isinstance(t_end, (int, float)) or t_end <= 0:
        raise _err(fname, "t_end", f"must be a positive number of seconds, got {t_end!r}")
    flags = {}
    for key, default in (("ramp_limit", False), ("mode_switching", True)):
        v = raw.get(key, default)
        if not isinstance(v, bool):
            raise _err(fname, key, f"must be true or false, got {v!r}")
        flags[key] = v
    onoff = raw.get("onoff", "limits")
    if onoff not in ONOFF:
        raise _err(fname, "onoff", f"{onoff!r} is not one of {', '.join(map(repr, ONOFF))}")
    trigger = raw.get("stop_trigger", "paper")
    if trigger not in STOP_TRIGGERS:
        raise _err(fname, "stop_trigger",
                   f"{trigger!r} is not one of {', '.join(map(repr, STOP_TRIGGERS))}")
    initial = raw.get("initial", {})
    bad = set(initial) - _INITIAL
    if bad:
        raise _err(fname, f"[initial] {sorted(bad)[0]}",
                   f"unknown key; allowed: {', '.join(sorted(_INITIAL))}")
    if not isinstance(raw["wind"], dict):
        raise _err(fname, "[wind]", "must be a table")
    wind = _build_wind(raw["wind"], fname, float(t_end), path.parent)
    return Scenario(name=path.stem, description=str(raw.get("description", "")),
                    params=_params_ref(raw["params"], fname, path.parent), t_end=float(t_end), wind=wind,
                    initial=dict(initial), paper=dict(raw.get("paper", {})), source=str(path),
                    wind_spec=dict(raw["wind"]), onoff=onoff, stop_trigger=trigger,
                    **flags)
