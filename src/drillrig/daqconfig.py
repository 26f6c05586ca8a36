"""DAQ configuration (``daq_configs/*.yaml``): chassis, modules and the channel → sensor → signal map.

This module parses the structure every stage needs (which raw channel is which sensor
and which canonical signal).  Hardware limits (ranges, rates, channel counts per module)
are checked by :mod:`drillrig.acquisition.hardware`, which builds on :class:`DaqConfig`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from drillrig.errors import ConfigError, LookupNameError
from drillrig.signals import CANONICAL_SIGNALS
from drillrig.validate import check_choice, check_number, parse_yaml, read_text, require_keys

MEASUREMENTS = ("voltage", "current", "bridge")


@dataclass(frozen=True)
class ChannelConfig:
    name: str                 # raw channel name in /raw
    signal: str               # canonical processed signal name
    physical_channel: str     # e.g. cDAQ1Mod1/ai0
    sensor: str               # calibration table name (calibrations/<sensor>.yaml)
    measurement: str          # voltage | current | bridge
    range: tuple[float, float]
    options: dict = field(default_factory=dict)  # terminal_config, shunt, excitation, linkage, ...

    @property
    def module_name(self) -> str:
        return self.physical_channel.split("/")[0]


@dataclass(frozen=True)
class DaqConfig:
    source: str                  # file name or run file it was read from
    text: str                    # verbatim YAML (stored in run files)
    data: dict
    sample_rate_hz: float
    channels: tuple[ChannelConfig, ...]

    @classmethod
    def from_text(cls, text: str, source: str = "<daq config>") -> DaqConfig:
        d = parse_yaml(text, source)
        require_keys(d, ("chassis", "modules", "sample_rate_hz", "channels"), source)
        rate = check_number(d["sample_rate_hz"], f"{source}: sample_rate_hz", lo=1.0, units="S/s")
        if not isinstance(d["channels"], list) or not d["channels"]:
            raise ConfigError(f"{source}: channels must be a non-empty list")
        chans, seen, seen_phys = [], set(), set()
        for i, c in enumerate(d["channels"]):
            where = f"{source}: channels[{i}]"
            require_keys(c, ("name", "signal", "physical_channel", "sensor", "measurement", "range"), where)
            where = f"{source}: channels[{i}] ({c['name']})"
            if c["name"] in seen:
                raise ConfigError(f"{where}: channel name {c['name']!r} used twice")
            if c["physical_channel"] in seen_phys:
                raise ConfigError(f"{where}: physical channel {c['physical_channel']!r} used twice")
            seen.add(c["name"])
            seen_phys.add(c["physical_channel"])
            check_choice(c["signal"], CANONICAL_SIGNALS, f"{where}.signal")
            check_choice(c["measurement"], MEASUREMENTS, f"{where}.measurement")
            r = c["range"]
            if not (isinstance(r, list) and len(r) == 2):
                raise ConfigError(f"{where}.range: expected [min, max], got {r!r}")
            lo = check_number(r[0], f"{where}.range[0]")
            hi = check_number(r[1], f"{where}.range[1]")
            if lo >= hi:
                raise ConfigError(f"{where}.range: expected min < max, got {r!r}")
            opts = {k: v for k, v in c.items()
                    if k not in ("name", "signal", "physical_channel", "sensor", "measurement", "range")}
            chans.append(ChannelConfig(c["name"], c["signal"], c["physical_channel"], c["sensor"],
                                       c["measurement"], (lo, hi), opts))
        return cls(source=source, text=text, data=d, sample_rate_hz=rate, channels=tuple(chans))

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> DaqConfig:
        return cls.from_text(read_text(path, "DAQ config"), str(path))

    @classmethod
    def from_run(cls, run) -> DaqConfig:
        if run.daq_config_text is None:
            raise ConfigError(f"{run.path}: run file holds no DAQ config (/meta/daq_config)")
        return cls.from_text(run.daq_config_text, f"{run.path}:/meta/daq_config")

    def channel(self, name: str) -> ChannelConfig:
        for c in self.channels:
            if c.name == name:
                return c
        raise LookupNameError(f"{self.source}: no channel {name!r}; known: {[c.name for c in self.channels]}")

    def channel_for_signal(self, signal: str) -> ChannelConfig:
        for c in self.channels:
            if c.signal == signal:
                return c
        raise LookupNameError(f"{self.source}: no channel gives signal {signal!r}; "
                              f"known signals: {[c.signal for c in self.channels]}")

    def section(self, key: str, default: Any = None) -> Any:
        """A free-form section of the config (e.g. ``geometry`` for the linkage dimensions)."""
        return self.data.get(key, default)
