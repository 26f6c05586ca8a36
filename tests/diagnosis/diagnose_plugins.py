"""Plug-in effects for the diagnose tests, outside drillrig (named by import path, never registered)."""
import numpy as np

from drillrig.simulation import Effect


class PackerLift(Effect):
    """A steady upward pull on the rear row unit's packer: beyond its down force the row unit leaves
    the ground and the model fails ("ru_link_3 left its range") — a candidate whose range the model
    cannot run to its end."""

    name = "packer_lift"
    description = "a steady upward pull on the rear row unit's packer"
    parameters = {"lift_n": (0.0, 0.0, 20000.0, "N")}

    def apply(self, inputs, params, conditions, rng):
        t = np.arange(inputs.n_steps) * inputs.dt_s
        inputs.add_external_force("packer_3_z", params["lift_n"] * np.clip(t - 1.0, 0.0, 1.0))
