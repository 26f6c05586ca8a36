"""The simulated chassis: a cDAQ-9174 with C Series modules in its slots, and the ADC model.

Module limits come from :mod:`drillrig.acquisition.hardware` (the same table the config
validation uses), so the simulator refuses what the hardware refuses.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillrig.acquisition.hardware import CHASSIS_MODEL, MODULES, ModuleSpec


def quantise(x: np.ndarray, lsb: float, lo: float, hi: float) -> np.ndarray:
    """What an ADC spanning [lo, hi) in codes of ``lsb`` returns for input ``x``: the nearest code, saturating
    at the end codes (lo, and hi − lsb: a 16-bit ±10.4 V converter tops out at 32767 codes).

    Parameters
    ----------
    x : ndarray
        The input (raw units: V, A or V/V).
    lsb : float
        The width of one code (units of ``x``).
    lo : float
        Bottom of the converter's span (units of ``x``).
    hi : float
        Top of the span, exclusive (units of ``x``).

    Returns
    -------
    ndarray
        The code nearest each input times ``lsb``, limited to the codes of ``lo`` and ``hi`` − ``lsb``.
    """
    return np.clip(np.round(x / lsb), np.round(lo / lsb), np.round(hi / lsb) - 1) * lsb


@dataclass(frozen=True)
class SimModule:
    name: str      # DAQmx device name, cDAQ1Mod1
    slot: int
    spec: ModuleSpec
    serial: int

    def physical_channels(self) -> list[str]:
        return [f"{self.name}/{c}" for c in self.spec.channel_names]


class SimChassis:
    """A cDAQ-9174 named ``name`` holding ``{slot: model}``.

    Parameters
    ----------
    name : str, default "cDAQ1"
        The chassis' DAQmx device name; the module in slot s is ``{name}Mod{s}``.
    slots : dict of int to str, optional
        Slot -> C Series module model (default ``{1: "NI-9220", 2: "NI-9237", 3: "NI-9203"}``).
    serial : int, default 0x1F2E3D00
        The chassis' serial number; the module in slot s reports ``serial + s``.
    """

    model = CHASSIS_MODEL

    def __init__(self, name: str = "cDAQ1", slots: dict[int, str] | None = None, serial: int = 0x1F2E3D00):
        slots = slots if slots is not None else {1: "NI-9220", 2: "NI-9237", 3: "NI-9203"}
        self.name = name
        self.serial = serial
        self.modules = {f"{name}Mod{s}": SimModule(f"{name}Mod{s}", s, MODULES[m], serial + s)
                        for s, m in sorted(slots.items())}
        self.present = True   # False once the "device removed" fault fires

    @classmethod
    def from_config(cls, hw) -> SimChassis:
        """The chassis a :class:`~drillrig.acquisition.hardware.HardwareConfig` describes."""
        return cls(hw.chassis_name, {m.slot: m.model for m in hw.modules})

    def device_names(self) -> list[str]:
        return [self.name, *self.modules] if self.present else []

    def module_of(self, physical_channel: str) -> SimModule | None:
        dev, _, ch = physical_channel.partition("/")
        mod = self.modules.get(dev.strip())
        if mod is None or ch.strip() not in mod.spec.channel_names:
            return None
        return mod
