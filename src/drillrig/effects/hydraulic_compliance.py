"""Hydraulic compliance at the row-unit cylinders: oil and hose springs behind a line restriction.

Physics
-------
The thesis modelled the row-unit cylinders as constant-force elements (pressure x area,
§3.4.1): the circuit's pressure control and accumulator supply or absorb whatever oil the
cylinder needs.  Real hoses and valves restrict the flow, so on fast motion the oil trapped
between the cylinder and the restriction is compressed: a spring of stiffness
k = beta A^2 / V (beta the effective bulk modulus of oil plus hose expansion, A the piston
area, V the trapped volume), which leaks back to the set pressure through the restriction
with time constant tau = c / k.  The cylinder then acts as a spring in series with a
dashpot (a Maxwell element) beside the constant set force: well above 1/(2 pi tau) it adds
stiffness k to the row-unit suspension (the row-unit bounce moves up, as a spring in
parallel with the packer/soil support predicts), near it it adds damping, below it the
constant-force behaviour is restored.  The thesis named hydraulic components among the
sources of the row-unit damping its model lacked (§5.2).

Model
-----
The kernel's series-compliance state (integrator.py): per row unit a force deviation h with
dh/dt = -k Ldot - h / tau added to the set force, L the cylinder length.  It is integrated by
backward Euler with the step's new cylinder rate (its stiffness enters the kernel's implicit
matrix beside the dampers), so it is stable over the whole range: integrated explicitly it
lagged a step behind the motion, a negative damping of about k dt / 2 that at 1e6 N/m threw
the row units out of their travel within a second (issue 9).

Orders of magnitude: A = 5.1e-4 m^2 (25.4 mm bore), beta_eff 0.2-1.4 GPa, V 0.1-2 L (cylinder
plus hose) give k ~ 1e4-1e6 N/m; the default 3e4 N/m is a soft, hose-dominated circuit.

References: Merritt (1967), Hydraulic Control Systems (effective bulk modulus, hydraulic
spring); thesis §3.4.1 and §5.2.
"""
from __future__ import annotations

from drillrig.simulation.effects import Effect


class HydraulicCompliance(Effect):
    """Maxwell-type hydraulic spring at each row-unit cylinder (thesis 5.2)."""

    name = "hydraulic_compliance"
    description = "oil/hose compliance behind a line restriction at the row-unit cylinders (thesis 5.2)"
    parameters = {
        "hydraulic_stiffness_n_per_m": (3.0e4, 1.0e3, 1.0e6, "N/m"),   # k = beta A^2 / V
        "relaxation_s": (0.5, 0.01, 10.0, "s"),                       # tau = c / k of the restriction
    }

    def apply(self, inputs, params, conditions, rng):
        inputs.set_coefficient("hydraulic_stiffness_n_per_m", params["hydraulic_stiffness_n_per_m"])
        inputs.set_coefficient("hydraulic_relaxation_s", params["relaxation_s"])
