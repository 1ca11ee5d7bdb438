"""Closed-loop simulation of the SWSE microgrid (reduced fidelity)."""

from .closed_loop import ClosedLoopModel, build_closed_loop
from .result import Event, SimulationResult
from .run import Stepper, initial_state, simulate
from .scenario import Scenario, list_scenarios, load_scenario

__all__ = ["ClosedLoopModel", "build_closed_loop", "Event", "SimulationResult", "Stepper",
           "initial_state", "simulate", "Scenario", "list_scenarios", "load_scenario"]
