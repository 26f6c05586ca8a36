"""Soil strength that varies with last season's furrows (thesis Fig. 4.8, §4.3.1).

Physics
-------
The thesis saw the row-unit response at the furrow pass frequency grow with the hydraulic
down-pressure and suspected a spatial dependency of the soil properties tied to the existing
furrows, below the opener's working depth (the opener homogenises the soil above it): the soil
near an old furrow (packed by last season's packer wheel) is firm, the soil between is looser.
Fig. 4.8 illustrates it with two Bekker curves, P1 (firm, k = 2500 kPa/m^n, n = 0.6) and P2
(less firm, k = 2600, n = 0.65): at the packer's ~125 kPa their sinkages differ by 2.6 mm, and
by more at 150 kPa, so a harder-pressed packer wheel turns the strength pattern into a larger
effective terrain input at the furrow wavelength (0.254 m rows crossed at 45 deg: 0.36 m).

Model
-----
Soil-strength multipliers (scaling kc/b + kphi of Eq. 2.9 node by node) correlated with the
furrow profile of the track: ``s = max(1 - a f / rms(f), 0.1)``, f the old-furrow height
(negative in the old grooves), so a > 0 makes the grooves firm.  Under the packer wheels the
pattern is the one of the row unit's own opener track (the packer rolls in the opener's
path; ``packer_amplitude``); under the walking-axle and tail wheels, the field tracks'
(``field_amplitude``, off by default: the thesis' suspicion concerns the packers).  The
multipliers act whatever the furrow geometry does (furrow_input off keeps them).

Default from Fig. 4.8: converting P1/P2's sinkage ratio at 125 kPa (9.4 / 6.8 mm) to the
packer soil's n = 0.8 gives a strength ratio of (9.4 / 6.8)^0.8 = 1.30, i.e. +-13 % about the
mean; for a furrow of sinusoidal shape (peak = sqrt(2) rms) a = 0.13 / sqrt(2) ~ 0.09.

Range
-----
-0.9 to 0.9 under the packers and the field wheels, on the packaged, the thesis-calibrated and
the priors' corner baselines (tests/effects/test_effect_ranges.py).  At |a| near 0.9 the soil in
half the grooves is at the 0.1 floor, and on a baseline with the opener-packer feedback at its
prior's top (0.75) the row units bounce hard, the openers now and then leaving the soil; the
kernel's Eq. 3.3 feedback stops at the surface there (an opener in the air tills nothing), so
they stay in their travel.  Before it did, such a run was thrown out after ~30 s (issue 9).

References: thesis §4.3.1 and Fig. 4.8 (Eq. 2.8); Bekker (1969), Introduction to
terrain-vehicle systems.
"""
from __future__ import annotations

import numpy as np

from drillrig.simulation.effects import Effect

MIN_MULTIPLIER = 0.1        # keeps the softest soil finite at large amplitudes


def furrow_strength(furrow_m: np.ndarray, amplitude: float) -> np.ndarray:
    """Strength multipliers 1 - a f / rms(f) (floored); ones where the track has no furrows."""
    rms = float(np.std(furrow_m))
    if rms == 0.0:
        return np.ones_like(furrow_m)
    return np.maximum(1.0 - amplitude * furrow_m / rms, MIN_MULTIPLIER)


class FurrowSoilStrength(Effect):
    """Firm soil near the old furrows, looser between (thesis Fig. 4.8)."""

    name = "furrow_soil_strength"
    description = "soil strength varying with last season's furrows (thesis Fig. 4.8)"
    parameters = {
        "packer_amplitude": (0.09, -0.9, 0.9, ""),     # a under the packers (Fig. 4.8 default, see above)
        "field_amplitude": (0.0, -0.9, 0.9, ""),       # a under the walking-axle and tail wheels
    }

    def apply(self, inputs, params, conditions, rng):
        for k in (1, 2, 3):
            inputs.scale_soil(f"packer_{k}", furrow_strength(inputs.furrow[f"opener_{k}"], params["packer_amplitude"]))
        if params["field_amplitude"] != 0.0:
            for t in ("walking_axle", "tail_wheel"):
                inputs.scale_soil(t, furrow_strength(inputs.furrow[t], params["field_amplitude"]))
