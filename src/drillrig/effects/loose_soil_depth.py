"""Looser soil under the packer at greater opener depth (thesis §4.3.1, Fig. 4.9).

Physics
-------
The packer wheel rolls on the soil its opener has just failed and loosened.  The thesis
expected "that a deeper opener setting would loosen (and thus soften) a deeper cross-section
of soil, lending to a more compliant terrain surface experienced by the packer wheel" and gave
it as the first reason the mean packer force fell by ~800 N from 25 to 50 mm (Fig. 4.9: "The
increased tillage depth loosened more soil in the furrow").  The baseline model's tilled soil
(the Bekker law of Fig. 4.8's P2, ``soil.tilled``) is the same at every depth.

A loose layer of thickness H over firm soil is softer, the thicker it is: under a plate the
pressure spreads into the loose layer and the sinkage it needs to carry a load grows with H
(Bekker's layered-soil observations; Wong 2008, §2.4).  With the layer thickness set by the
opener (H ≈ depth setting d), the packer's soil modulus is taken as a power of the depth:
``k(d) = k(d_ref) (d_ref / d)^m`` — m = 0 is the baseline, m = 1 makes the modulus inversely
proportional to the loosened depth.  In Bekker's law p = k u^n a softer soil sinks more under
the same load; for a rigid wheel the static sinkage ``z0 = [3 W / ((3 − n) k b sqrt(D))]^(2/(2n+1))``
(Bekker 1969) grows as k^(−2/(2n+1)): the packer sits lower, the row unit follows it down, the
opener runs deeper (more lift and draft, so less packer force), and the packer's contact is
more compliant (a lower row-unit bounce on the packer).

Model
-----
The soil-strength multipliers of the three packer tracks are scaled by ``(d_ref / d)^m``
(``SimulationInputs.scale_soil``, which scales kc/b + kphi of Eq. 2.9), d the depth setting.

Defaults: d_ref = 25 mm (the shallow setting the baseline's tilled soil stands for), m = 0.5
(the modulus falls by 29 % from 25 to 50 mm).  Range m in [0, 2]: at 2 and 100 mm the soil is
1/16 as strong, still carrying the packer (sinkage ~5x the baseline's).

References: thesis §4.3.1 (Figs. 4.8, 4.9); Bekker, M. G. (1969), Introduction to
terrain-vehicle systems; Wong, J. Y. (2008), Theory of ground vehicles, 4th ed.
"""
from __future__ import annotations

from drillrig.simulation.effects import Effect


def strength_factor(depth_mm: float, reference_depth_mm: float, exponent: float) -> float:
    """Soil-modulus factor (d_ref / d)^m of the packer's loosened soil at depth setting ``depth_mm``."""
    return (reference_depth_mm / max(depth_mm, 1.0)) ** exponent


class LooseSoilDepth(Effect):
    """The packer's tilled soil softer the deeper the opener loosened it (thesis 4.3.1)."""

    name = "loose_soil_depth"
    description = "softer soil under the packer the deeper the opener works (thesis 4.3.1, Fig. 4.9)"
    parameters = {
        "softening_exponent": (0.5, 0.0, 2.0, ""),          # m in (d_ref / d)^m
        "reference_depth_mm": (25.0, 5.0, 100.0, "mm"),     # d_ref: the depth the baseline soil stands for
    }

    def apply(self, inputs, params, conditions, rng):
        factor = strength_factor(conditions.depth_mm, params["reference_depth_mm"], params["softening_exponent"])
        for k in (1, 2, 3):
            inputs.scale_soil(f"packer_{k}", factor)
