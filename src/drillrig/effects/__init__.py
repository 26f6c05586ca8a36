"""The effects library: switchable, parameterised physics the baseline model lacks (thesis
§4.3.3, §5.2, DESIGN.md §7), and the plug-in interface for adding more.

Built-in candidates (one module each, registered through the ``drillrig.effects`` entry-point
group in drillrig's own ``pyproject.toml``, exactly as a plug-in registers):

=============================  ==================================================================
``residue_clumps``             plant residue lumps passing under the packer wheels (§4.3.3)
``coulomb_friction``           joint friction in the row-unit links and cylinder seal (§5.2)
``velocity_dependent_sinkage`` Grahn (1991) loading-rate dependent pressure-sinkage (§5.2)
``furrow_soil_strength``       soil firm near the old furrows, loose between (Fig. 4.8)
``furrow_smoothing``           old furrows filled by soil thrown from the openers, more at speed (§5.2)
``stone_impacts``              impulsive draft and lift at the openers from buried stones
``hydraulic_compliance``       oil/hose compliance and line restriction at the row-unit cylinders
``tillage_smoothing``          the opener tills its packer's path: old furrows smoothed with depth and speed (§4.3.1)
``loose_soil_depth``           softer soil under the packer the deeper the opener works (§4.3.1, Fig. 4.9)
``opener_soil_damping``        velocity-related soil resistance on the buried opener, more at depth (§4.3.1, §5.2)
=============================  ==================================================================

Writing an effect (a plug-in)
-----------------------------
Subclass :class:`drillrig.simulation.effects.Effect`, give it a ``name``, a ``parameters``
table ``{param: (default, lo, hi, units)}`` and an ``apply(inputs, params, conditions, rng)``
that edits the :class:`~drillrig.simulation.inputs.SimulationInputs` before the kernel starts
(``add_height``, ``scale_soil``, ``add_external_force``, ``set_coefficient``, the ``furrow`` and
``roughness`` tracks).  ``params`` arrive range-checked with defaults filled in; draw random
numbers only from ``rng`` (seeded per run, so simulations with and without the effect share
the terrain: common random numbers).  Then either

* register it in your package's metadata::

      [project.entry-points."drillrig.effects"]
      my_effect = "my_package.module:MyEffect"

  and ``pip install`` the package; ``--effect my_effect:param=value`` then finds it; or
* name it by import path without installing: ``--effect my_package.module:MyEffect``.

``analysis/example_plugin`` is a complete, installable example.
"""
from __future__ import annotations

from drillrig.simulation.effects import EFFECTS, Effect, get_effect

CANDIDATES = ("residue_clumps", "coulomb_friction", "velocity_dependent_sinkage", "furrow_soil_strength",
              "furrow_smoothing", "stone_impacts", "hydraulic_compliance", "tillage_smoothing", "loose_soil_depth",
              "opener_soil_damping")

__all__ = ["CANDIDATES", "Effect", "get_effect", "list_effects"]


def list_effects() -> dict[str, str]:
    """Every known effect (baseline switches, built-in candidates, installed plug-ins):
    name -> :meth:`Effect.describe` text, sorted by name.

    Returns
    -------
    dict of str to str
        Effect name -> its description: a summary line, then one line per parameter with its
        default, units and range.
    """
    return {name: get_effect(name).describe() for name in EFFECTS.names()}
