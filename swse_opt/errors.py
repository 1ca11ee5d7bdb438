"""Exception types of swse_opt.

Every error a user can provoke with bad input is one of these, with a message that names
the file, key, row or value at fault and what is allowed.
"""

from __future__ import annotations


class SwseError(Exception):
    """Base class of all swse_opt errors meant to be shown to a user as one line."""


class ParameterError(SwseError, ValueError):
    """A parameter set is malformed, incomplete, out of range or inconsistent."""


class ScenarioError(SwseError, ValueError):
    """A scenario file is malformed or refers to something that does not exist."""


class WindDataError(SwseError, ValueError):
    """A wind series (array or CSV) is empty, non-finite, negative or not increasing in time."""


class SimulationError(SwseError, RuntimeError):
    """The integrator failed.

    Attributes
    ----------
    t_s : float
        Time of the failure (s).
    states : dict
        Names and values of the offending (non-finite or diverging) states.
    partial : SimulationResult or None
        The result up to the last good sample.
    """

    def __init__(self, message: str, t_s: float, states: dict, partial=None):
        super().__init__(message)
        self.t_s = t_s
        self.states = states
        self.partial = partial


class SchedulerError(SwseError, ValueError):
    """A scheduler was configured with an impossible horizon, step, run length or forecast."""


class InputError(SwseError, ValueError):
    """An argument of a library function is outside its allowed range (e.g. a negative or NaN
    wind speed, a non-positive run length, an unknown method name)."""


class OutputError(SwseError, OSError):
    """An output file cannot be written: its folder is missing or not writable, the path is a
    directory, its suffix is not one the writer knows, or the optional writer is not installed."""


class PowerCurveError(SwseError, ValueError):
    """A power curve (CSV or database entry) is missing, malformed or cannot be fitted."""
