"""Switchable physical effects: the plug-in interface of the simulator.

An effect edits a run's :class:`~drillrig.simulation.inputs.SimulationInputs` before the
kernel starts: input tracks (terrain heights per wheel track, soil-strength multipliers),
external force series per body point, or the coefficients of the kernel's built-in force
laws (all neutral by default: tanh-regularised Coulomb friction and viscous damping in the
row-unit links and cylinders, hydraulic compliance in series with the cylinders, Grahn-type
velocity-dependent sinkage, tool-force scale, opener-packer feedback).  So an effect needs no
Python inside the time loop.  Examples of how the thesis' candidate effects fit:

==============================  ===========================================================
residue clumps under the packer ``inputs.add_height("packer_k", lumps)`` at random x
Coulomb friction                ``set_coefficient("link_coulomb_nm", T)`` / cylinder friction
velocity-dependent sinkage      ``set_coefficient("sinkage_rate_exponent", m)``
furrow-varying soil strength    ``inputs.scale_soil(track, 1 + a * furrow / rms)``
speed-dependent furrow smoothing filter ``inputs.furrow[track]`` or set ``inputs.furrow_gain``
stone impacts                   ``inputs.add_external_force("opener_k_x", impulses)``
hydraulic compliance            ``set_coefficient("hydraulic_stiffness_n_per_m", k)``
==============================  ===========================================================

A plug-in subclasses :class:`Effect` and registers under the entry-point group
``drillrig.effects`` (or is named ``module:Class``).  The baseline switches of the parameter
set (``switches.*``) are effects too: when a switch is off its effect's ``apply`` runs.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from drillrig.utils.errors import ConfigError, LookupNameError
from drillrig.utils.registry import Registry
from drillrig.utils.validate import check_number

if TYPE_CHECKING:  # the model (numba, scipy) loads only when a simulation runs
    from drillrig.simulation.model import Conditions

EFFECTS = Registry("drillrig.effects", "effect")


class Effect:
    """Base class.  ``parameters`` maps name -> (default, lo, hi, units)."""

    name: str = ""
    parameters: dict[str, tuple[float, float, float, str]] = {}
    description: str = ""

    def describe(self) -> str:
        lines = [f"{self.name}: {self.description or '(no description)'}"]
        for k, (d, lo, hi, u) in self.parameters.items():
            lines.append(f"  {k} = {d} {u} (range {lo} .. {hi})")
        return "\n".join(lines)

    def resolve(self, params: dict[str, Any] | None) -> dict[str, float]:
        """Defaults filled in, every value range-checked."""
        params = dict(params or {})
        unknown = sorted(set(params) - set(self.parameters))
        if unknown:
            raise ConfigError(f"effect {self.name!r}: unknown parameter(s) {unknown}; "
                              f"known: {sorted(self.parameters)}")
        out = {}
        for k, (d, lo, hi, u) in self.parameters.items():
            out[k] = check_number(params.get(k, d), f"effect {self.name!r}: {k}", lo=lo, hi=hi, units=u)
        return out

    def apply(self, inputs, params: dict[str, float], conditions: Conditions, rng: np.random.Generator) -> None:
        raise NotImplementedError


def get_effect(name: str) -> Effect:
    """The effect registered as ``name``.

    Parameters
    ----------
    name : str
        A built-in or plug-in effect (entry-point group ``drillrig.effects``).

    Returns
    -------
    Effect
        An instance, its parameters at their defaults.

    Raises
    ------
    drillrig.utils.errors.LookupNameError
        Listing the registered names; or naming what ``name`` loaded when that is not an
        :class:`Effect` subclass or instance (``module:attr`` can name anything importable).
    """
    obj = EFFECTS.get(name)
    effect = obj() if isinstance(obj, type) and issubclass(obj, Effect) else obj
    if not isinstance(effect, Effect):
        raise LookupNameError(f"effect {name!r} names {obj!r}, not an effect: expected a subclass of "
                              f"drillrig.simulation.Effect (module:Class) or a registered effect name; "
                              f"known effects: {EFFECTS.names()}")
    return effect


@dataclass(frozen=True)
class EffectSpec:
    """An effect named on the command line: a registered name or ``module:Class``, and its parameters."""

    name: str
    params: dict = field(default_factory=dict)


def _spec_value(text: str):
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def parse_effect_spec(spec: str) -> EffectSpec:
    """``NAME[:param=value,…]`` → :class:`EffectSpec`.

    ``NAME`` may itself be ``module:Class`` (a plug-in given by import path): the parameter
    list is the part after the last ``:`` only if it contains ``=``.  Values become bool
    (true/false), int, float or, failing those, str.
    """
    spec = spec.strip()
    head, sep, tail = spec.rpartition(":")
    name, plist = (head, tail) if sep and "=" in tail else (spec, "")
    if sep and "=" not in tail and head in EFFECTS.names():   # a known effect, so the tail is a parameter
        raise ConfigError(f"--effect {spec!r}: parameter {tail!r} has no value; expected NAME[:param=value,…], "
                          f"e.g. {head}:{tail}=0.5")
    if not name or name.startswith(":") or name.endswith(":"):
        raise ConfigError(f"--effect {spec!r}: no effect name; expected NAME[:param=value,…]")
    params = {}
    for item in filter(None, (p.strip() for p in plist.split(","))):
        key, eq, val = item.partition("=")
        if not eq or not key.strip() or not val.strip():
            raise ConfigError(f"--effect {spec!r}: parameter {item!r} is not key=value; "
                              f"expected NAME[:param=value,…], e.g. residue_clumps:rate_per_m=0.5")
        if key.strip() in params:
            raise ConfigError(f"--effect {spec!r}: parameter {key.strip()!r} given twice")
        params[key.strip()] = _spec_value(val.strip())
    return EffectSpec(name, params)


def effect_spec_text(name: str, params: dict, digits: int = 4) -> str:
    """``NAME[:param=value,…]``, what :func:`parse_effect_spec` reads back: an effect as a command line
    names it, its values to ``digits`` significant digits."""
    return name + (":" + ",".join(f"{k}={v:.{digits}g}" for k, v in params.items()) if params else "")


def parse_effect_specs(specs: Iterable[str], option: str = "--effect") -> list[EffectSpec]:
    """Every ``option`` given, as :func:`parse_effect_spec` reads it; an effect named twice is refused
    (it would be applied twice, doubling it).

    Parameters
    ----------
    specs : iterable of str
        The values given, ``NAME[:param=value,…]`` each.
    option : str
        The option they came from, for messages.

    Returns
    -------
    list of EffectSpec
        In the order given.
    """
    out: list[EffectSpec] = []
    for spec in map(parse_effect_spec, specs):
        if any(s.name == spec.name for s in out):
            raise ConfigError(f"{option} {spec.name}: given twice, and an effect is applied once; give it once, "
                              f"with the parameters you mean")
        out.append(spec)
    return out


def register(cls):
    EFFECTS.register(cls.name, cls)
    return cls


# -- the baseline switches ------------------------------------------------------------------
@register
class FurrowInput(Effect):
    """Off: the residual furrows of last season are left out of every terrain profile (3.4.2)."""

    name = "furrow_input"
    description = "Off: the residual furrows of last season are left out of every terrain profile (3.4.2)"

    def apply(self, inputs, params, conditions, rng):
        inputs.furrow_gain = 0.0


@register
class OpenerPackerFeedback(Effect):
    """Off: the packer terrain keeps Eq. 3.3's averaging but not the opener's displacement."""

    name = "opener_packer_feedback"
    description = "Off: the packer terrain keeps Eq. 3.3's averaging but not the opener's displacement"

    def apply(self, inputs, params, conditions, rng):
        inputs.set_coefficient("feedback_fraction", 0.0)


@register
class SoilToolForces(Effect):
    """Off: no McKyes-Ali draft or lift and no side adhesion at the openers (4.3.1)."""

    name = "soil_tool_forces"
    description = "Off: no McKyes-Ali draft or lift and no side adhesion at the openers (4.3.1)"

    def apply(self, inputs, params, conditions, rng):
        inputs.set_coefficient("tool_force_scale", 0.0)


class _TerrainInput(Effect):
    tracks: tuple[str, ...] = ()

    def apply(self, inputs, params, conditions, rng):
        for t in self.tracks:
            inputs.roughness[t] = np.zeros_like(inputs.roughness[t])
            inputs.furrow[t] = np.zeros_like(inputs.furrow[t])


@register
class TerrainWalkingAxle(_TerrainInput):
    """Off: flat terrain under the walking-axle wheels (single-input study, 4.3.2)."""

    name = "terrain_walking_axle"
    description = "Off: flat terrain under the walking-axle wheels (single-input study, 4.3.2)"
    tracks = ("walking_axle",)


@register
class TerrainTailWheel(_TerrainInput):
    """Off: flat terrain under the tail wheel."""

    name = "terrain_tail_wheel"
    description = "Off: flat terrain under the tail wheel"
    tracks = ("tail_wheel",)


@register
class TerrainRowUnits(_TerrainInput):
    """Off: flat terrain at the openers (and so, through Eq. 3.3, at the packers)."""

    name = "terrain_row_units"
    description = "Off: flat terrain at the openers (and so, through Eq. 3.3, at the packers)"
    tracks = ("opener_1", "opener_2", "opener_3")


SWITCHES = ("furrow_input", "opener_packer_feedback", "soil_tool_forces", "terrain_walking_axle",
            "terrain_tail_wheel", "terrain_row_units")
