"""Velocity-dependent sinkage: soil that is stiffer the faster it is loaded (Grahn 1991, §5.2).

Physics
-------
Bekker's pressure-sinkage law p = (kc/b + kphi) u^n (thesis Eq. 2.9) comes from slow plate
tests and misses the rate dependence soil strength shows.  Grahn (1991) extended the Bekker
model with the penetration velocity (implemented by Fassbender et al. 1997, as cited in thesis
§5.2): the faster a point of soil is pressed, the higher the pressure at a given sinkage.  A
rolling wheel loads the soil ahead of its lowest point at the penetration rate
w = v tan(theta) (theta the angle of the contact point from the bottom), so the faster the
machine, the stiffer the soil it meets: static sinkage falls with speed, the contact becomes
stiffer (bounce frequencies of the walking axle and row units rise), and rolling resistance
falls.  The thesis could not measure these coefficients and recommended exploring them.

Model
-----
The kernel's factor on the virgin-loading pressure (soil.py), at every loaded node,
``p = (kc/b + kphi) u^n ((w_ref + w)/w_ref)^m``, w the node's downward loading rate (rolling plus
the treadband's own sinking), with exponent m = ``sinkage_rate_exponent`` and w_ref =
``reference_speed_mps`` (the loading rate at which the plate tests were made).  Unloading and
reloading (Eqs. 2.14-2.16) are unchanged.

References: Grahn, M. (1991), Prediction of sinkage and rolling resistance for off-the-road
vehicles considering penetration velocity, J. Terramechanics 28(4); thesis §5.2.
"""
from __future__ import annotations

from drillrig.simulation.effects import Effect


class VelocityDependentSinkage(Effect):
    """Grahn-type loading-rate dependent pressure-sinkage at every tire (thesis 5.2)."""

    name = "velocity_dependent_sinkage"
    description = "Grahn (1991) loading-rate dependent pressure-sinkage (thesis 5.2)"
    parameters = {
        "sinkage_rate_exponent": (0.1, 0.0, 0.5, ""),       # m: pressure factor ((w_ref + w)/w_ref)^m
        "reference_speed_mps": (0.1, 0.005, 2.0, "m/s"),    # w_ref: loading rate of the plate tests
    }

    def apply(self, inputs, params, conditions, rng):
        inputs.set_coefficient("sinkage_rate_exponent", params["sinkage_rate_exponent"])
        inputs.set_coefficient("sinkage_rate_reference_mps", params["reference_speed_mps"])
