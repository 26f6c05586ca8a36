"""Coulomb (dry) friction in the row-unit link joints and the row-unit cylinder seal (§5.2).

Physics
-------
The thesis' row units were under-damped in the model (§5.2: "some of the unaccounted damping
can be attributed to joint friction, hydraulic components ..."), and the model's damping and
friction values were estimates with evident sensitivity.  Dry friction resists relative motion
with a force of fixed magnitude: below the break-away level the joint sticks and small
excitation is blocked; above it the friction dissipates 4 F_c X per cycle of amplitude X.  The
response is therefore not linear in the excitation (a stick-slip signature): relatively more
is removed at small amplitude than at large.

Model
-----
The kernel's tanh-regularised Coulomb laws (integrator.py; implicit in velocity so they stay
stable): a torque ``-T tanh(qdot_link / 0.01 rad/s)`` on each relative link angle (the four
pins of the parallel linkage lumped) and a force ``-F tanh(Ldot / 5 mm/s)`` along each row-unit
cylinder.  By virtual work a seal force F acts on the link like a joint torque F |dL/dtheta|.

Orders of magnitude: pins of ~12 mm radius in bushings (mu 0.1-0.3) under ~3 kN give
~4-10 N m per pin, 4 pins per linkage; a 25 mm cylinder seal drags about 1-5 % of the
~4 kN it can push (order of magnitude for lip seals, e.g. Merritt 1967, Hydraulic Control Systems).

References: thesis §5.2; Armstrong-Helouvry, Dupont & Canudas de Wit (1994), A survey of
models, analysis tools and compensation methods for the control of machines with friction,
Automatica 30(7).
"""
from __future__ import annotations

from drillrig.simulation.effects import Effect


class CoulombFriction(Effect):
    """Dry friction in the row-unit link pins and the cylinder seal (thesis 5.2)."""

    name = "coulomb_friction"
    description = "Coulomb friction in the row-unit link joints and cylinder seal (thesis 5.2)"
    parameters = {
        "link_coulomb_nm": (20.0, 0.0, 300.0, "N m"),      # lumped pin friction torque per linkage
        "cylinder_coulomb_n": (0.0, 0.0, 1000.0, "N"),     # seal friction per row-unit cylinder
    }

    def apply(self, inputs, params, conditions, rng):
        inputs.set_coefficient("link_coulomb_nm", params["link_coulomb_nm"])
        inputs.set_coefficient("cylinder_coulomb_n", params["cylinder_coulomb_n"])
