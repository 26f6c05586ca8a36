"""Example drillrig effect plug-in: out-of-round packer wheels.

Physics
-------
A packer wheel whose rim is eccentric by e (a bent rim, an off-centre bearing, a lump of soil
stuck to the tread) lifts its axle by e cos(phi) as it turns, phi = x / R the rolling angle.
To the row unit this is a height input of wavelength 2 pi R (1.45 m for a 0.23 m packer)
along its path: a response peak at the speed-proportional frequency v / (2 pi R), which
``drillrig diagnose`` matches against the machine's wheel circumferences.

Model
-----
``e cos(x / R + phi_k)`` added to each packer track's ``extra_height``, one random phase per
row unit (``rng``: the same seed gives the same phases).
"""
from __future__ import annotations

import numpy as np

from drillrig.simulation.effects import Effect


class PackerRunout(Effect):
    """Eccentric packer wheels: a height input of one wavelength per wheel revolution."""

    name = "packer_runout"
    description = "out-of-round packer wheels (input at v / (2 pi R))"
    parameters = {
        "eccentricity_m": (0.002, 0.0, 0.02, "m"),     # rim run-out amplitude
        "radius_m": (0.23, 0.05, 1.0, "m"),           # rolling radius (sim/plotdrill.yaml: tires.packer)
    }

    def apply(self, inputs, params, conditions, rng):
        x = inputs.x_m
        for k in (1, 2, 3):
            phase = rng.uniform(0.0, 2.0 * np.pi)
            inputs.add_height(f"packer_{k}", params["eccentricity_m"] * np.cos(x / params["radius_m"] + phase))
