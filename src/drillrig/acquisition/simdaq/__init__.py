"""A simulated cDAQ-9174 that the real ``nidaqmx`` client drives over gRPC (see :mod:`.server`)."""
from drillrig.acquisition.simdaq.device import SimChassis, quantise
from drillrig.acquisition.simdaq.faults import FAULT_KINDS, Fault
from drillrig.acquisition.simdaq.scenarios import (ChannelSignal, RunFileScenario, Tone, ToneScenario,
                                                    default_scenario_factory, tone_set_for_config)
from drillrig.acquisition.simdaq.server import SimulatedCDAQ

__all__ = ["SimChassis", "quantise", "FAULT_KINDS", "Fault", "ChannelSignal", "RunFileScenario", "Tone",
           "ToneScenario", "default_scenario_factory", "tone_set_for_config", "SimulatedCDAQ"]
