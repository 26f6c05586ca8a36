"""The 2-D plot-drill simulator (thesis Chapter 3, Appendix A): ``simulate``, ``simulate_many``."""
from drillrig.simulation.api import SimulationResult, simulate, simulate_many, test_matrix
from drillrig.simulation.effects import EFFECTS, Effect, get_effect
from drillrig.simulation.inputs import SimulationInputs
from drillrig.simulation.model import Conditions, SimulationError
from drillrig.simulation.parameters import Parameters

__all__ = ["simulate", "simulate_many", "test_matrix", "SimulationResult", "Conditions", "SimulationError",
           "Parameters", "Effect", "EFFECTS", "get_effect", "SimulationInputs"]
