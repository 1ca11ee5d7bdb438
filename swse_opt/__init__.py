"""swse_opt: design, tuning and scheduling of a battery-less wind-to-hydrogen microgrid.

One DFIG wind turbine feeds one alkaline electrolyzer through a 24-pulse current-source-fed
rectifier and a 16-phase interleaved buck (the SWSE microgrid of Yang et al.). Parameters are data
(``models/``), components are symbolic CasADi factories (``swse_opt.components``), analyses read
the same declaration (``steady``, ``simulation``, ``scheduling``).
"""

from .errors import (
                     InputError,
                     OutputError,
                     ParameterError,
                     ScenarioError,
                     SchedulerError,
                     SimulationError,
                     SwseError,
                     WindDataError,
)
from .params import SystemParams, list_param_sets, load_params
from .simulation import SimulationResult, list_scenarios, load_scenario, simulate
from .units import BaseValues

__version__ = "0.1.0"

__all__ = ["InputError", "OutputError", "ParameterError", "ScenarioError", "SchedulerError", "SimulationError", "SwseError",
           "WindDataError", "SystemParams", "list_param_sets", "load_params", "SimulationResult",
           "list_scenarios", "load_scenario", "simulate", "BaseValues"]
