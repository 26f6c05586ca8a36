"""Speed-dependent smoothing of the old furrows by soil thrown from the openers (§5.2).

Physics
-------
A hoe opener throws the failed soil up and sideways, and the faster it goes the farther the
soil flies (Hasimu & Chen 2014 on soil throw by opener designs; thesis §5.2: "the amount of
soil that remains in the furrow is dependent on tool geometry, velocity, and soil
conditions").  On a drill whose rows (0.254 m) cross last season's furrows at ~45 deg, soil
thrown from the neighbouring openers lands across the old grooves in the path of each row
unit, partly filling them before that row unit's opener and packer arrive.  Ballistic throw
distance grows as v^2, so the filled fraction grows with speed and saturates: the furrow
input to the row units, and with it the response at the furrow pass frequency v / 0.36 m,
is reduced more at high speed.

Model
-----
The old-furrow component of each row unit's opener track (and so, through Eq. 3.3, its
packer track) is scaled by ``1 - max_fill v^2 / (v^2 + v_half^2)``; the walking-axle and
tail-wheel tracks (no openers ahead of them) keep their furrows.

References: thesis §5.2; Hasimu, A. & Chen, Y. (2014), Soil disturbance and draft force of
selected seed openers, Soil & Tillage Research 140; Solhjou et al. (2012, 2013) on soil
translocation by opener geometry.
"""
from __future__ import annotations

from drillrig.simulation.effects import Effect


def filled_fraction(speed_mps: float, max_fill: float, half_fill_speed_mps: float) -> float:
    """Fraction of the old-furrow amplitude filled at ``speed_mps`` (ballistic throw ~ v^2)."""
    v2 = speed_mps ** 2
    return max_fill * v2 / (v2 + half_fill_speed_mps ** 2)


class FurrowSmoothing(Effect):
    """Old furrows in the row units' path filled by thrown soil, more at higher speed (thesis 5.2)."""

    name = "furrow_smoothing"
    description = "speed-dependent furrow filling by soil thrown from the openers (thesis 5.2)"
    parameters = {
        "max_fill": (0.8, 0.0, 1.0, ""),                  # filled fraction at high speed
        "half_fill_speed_mps": (3.0, 0.3, 20.0, "m/s"),   # speed at which half of max_fill is reached
    }

    def apply(self, inputs, params, conditions, rng):
        gain = 1.0 - filled_fraction(conditions.speed_mps, params["max_fill"], params["half_fill_speed_mps"])
        for k in (1, 2, 3):
            inputs.furrow[f"opener_{k}"] = gain * inputs.furrow[f"opener_{k}"]
