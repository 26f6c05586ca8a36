"""Inputs the effect library does not have, kept out of every registry: diagnose never tries them.

Used by the residual tests as the "field" the model lacks.  Written on their own (not through the
residual module's probes), and a little less tidy than a probe: the undulation's amplitude wanders
by ±20 % over 37 m, the engine's frequency by ±0.3 rad of phase.
"""
import numpy as np

from drillrig.simulation import Effect

TERRAIN = ("walking_axle", "tail_wheel", "opener_1", "opener_2", "opener_3")


class FieldUndulation(Effect):
    """A long undulation of the field surface across the machine's width (every wheel meets it)."""

    name = "field_undulation"
    parameters = {"wavelength_m": (1.5, 0.2, 20.0, "m"), "amplitude_m": (0.003, 0.0, 0.05, "m")}

    def apply(self, inputs, params, conditions, rng):
        x = inputs.x_m
        phase = rng.uniform(0, 2 * np.pi)
        z = params["amplitude_m"] * (1 + 0.2 * np.sin(2 * np.pi * x / 37.0)) * np.sin(
            2 * np.pi * x / params["wavelength_m"] + phase)
        for t in TERRAIN:
            inputs.add_height(t, z * inputs.taper[t])


class BoomVibration(Effect):
    """An engine or fan on the boom shaking it vertically at a fixed frequency."""

    name = "boom_vibration"
    parameters = {"frequency_hz": (7.3, 0.5, 40.0, "Hz"), "force_n": (300.0, 0.0, 1e4, "N")}

    def apply(self, inputs, params, conditions, rng):
        t = inputs.t_s
        wander = 0.3 * np.sin(2 * np.pi * 0.05 * t + rng.uniform(0, 2 * np.pi))
        ramp = np.clip(t / 1.0, 0, 1)
        inputs.add_external_force("boom_z", params["force_n"] * ramp * np.sin(2 * np.pi * params["frequency_hz"] * t
                                                                               + wander))
