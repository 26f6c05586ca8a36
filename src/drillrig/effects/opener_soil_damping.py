"""Damping of the row unit by the buried opener, growing with depth (thesis §4.3.1, §5.2).

Physics
-------
The thesis expected more row-unit vibration at the deeper setting (tillage forces grow with
depth) and measured less: "the row unit appeared to be more effectively damped when the depth
was increased to 50 mm … it was hypothesized that the hoe opener effectively dampens the motion
of the row unit at a greater depth setting.  This could be due to either an increase in
soil-tool friction forces as the contact area of the tool increased, and/or the increase in
soil above the opener wing acts to anchor the wing portion of the hoe opener" (§4.3.1); and
§5.2: "Resistance to the motion of the tool entering or exiting the soil vertically is
probable, but unaccounted for by the basic models … frictional and velocity-related stresses
may also be appropriate to include".  The baseline has the side adhesion (a friction that
saturates above 5 mm/s) and the McKyes–Ali lift, which acts as a spring, not a damper.

A velocity-related shear stress on the buried faces of the opener, ``τ = c' ż`` against the
opener's vertical velocity ż, gives a vertical damping ``c_z = c' A`` proportional to the buried
area ``A = 2 L_side d`` (both sides of the shank and point, length L_side along travel, buried
depth d).  On the parallel linkage the opener moves vertically by ``ż = L cos θ θ̇`` for a
link rotation θ̇ (link length L at angle θ), so the damper acts on the link as a torque damping
``c_θ = c_z (L cos θ)²``.

Model
-----
The row-unit link damping (``link_viscous_nms_per_rad``; baseline ``row_unit.link_viscous_nms_per_rad``)
is raised by ``c' 2 L_side d (L cos θ)²`` with d the depth setting and L_side, L, θ from the
parameter set (``tool.side_length_m``, ``geometry.ru_link_length_m``, ``geometry.ru_link_angle_rad``).
The link acts between the row unit and the subframe, not the soil; the subframe moves an order
of magnitude less than the row unit (thesis Fig. 4.10 vs Fig. 4.5), so the row unit's motion
relative to the subframe stands in for its motion relative to the soil.

Orders of magnitude: the side adhesion's 1500 Pa reached at its 5 mm/s activation is a slope of
3e5 N s/m³ at small speeds, the upper end of the range; the default 3e4 N s/m³ adds ~470 N s/m at
the opener at 50 mm (about the baseline link damping's 470 N s/m at the packer), half that at
25 mm.  Implicit in the kernel (the link damping enters the Newton matrix), so stable over the
whole range.

References: thesis §4.3.1 and §5.2; McKyes, E. (1985), Soil cutting and tillage (soil-metal
adhesion and friction on tool faces).
"""
from __future__ import annotations

import math

from drillrig.simulation.effects import Effect


def link_damping_nms_per_rad(side_viscosity_ns_per_m3: float, depth_mm: float, side_length_m: float,
                             link_length_m: float, link_angle_rad: float) -> float:
    """Link torque damping c' 2 L_side d (L cos θ)² (N m s/rad) of the buried opener's sides."""
    c_z = side_viscosity_ns_per_m3 * 2.0 * side_length_m * depth_mm * 1e-3
    return c_z * (link_length_m * math.cos(link_angle_rad)) ** 2


class OpenerSoilDamping(Effect):
    """Velocity-related soil resistance on the buried opener, growing with depth (thesis 4.3.1, 5.2)."""

    name = "opener_soil_damping"
    description = "velocity-related soil resistance on the buried opener, more at depth (thesis 4.3.1, 5.2)"
    parameters = {
        "side_viscosity_ns_per_m3": (3.0e4, 0.0, 3.0e5, "N s/m^3"),   # c': shear stress per vertical speed
    }

    def apply(self, inputs, params, conditions, rng):
        p = inputs.params
        extra = link_damping_nms_per_rad(params["side_viscosity_ns_per_m3"], conditions.depth_mm,
                                         p["tool.side_length_m"], p["geometry.ru_link_length_m"],
                                         p["geometry.ru_link_angle_rad"])
        base = inputs.coefficients.get("link_viscous_nms_per_rad", p["row_unit.link_viscous_nms_per_rad"])
        inputs.set_coefficient("link_viscous_nms_per_rad", base + extra)
