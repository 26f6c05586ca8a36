"""DAQ config: the plot-drill mapping parses, and mistakes are named by file and key."""
import pytest

from drillrig.daqconfig import DaqConfig
from drillrig.errors import ConfigError, LookupNameError
from drillrig.signals import CANONICAL_SIGNALS


def test_plotdrill_maps_every_canonical_signal_once(repo):
    cfg = DaqConfig.from_file(repo / "daq_configs" / "plotdrill.yaml")
    signals = [c.signal for c in cfg.channels]
    assert sorted(signals) == sorted(CANONICAL_SIGNALS)
    assert cfg.channel_for_signal("angle_boom_sf").options["linkage"] == "boom_sf"
    assert {c.module_name for c in cfg.channels} == {"cDAQ1Mod1", "cDAQ1Mod2", "cDAQ1Mod3"}


def _cfg(channels: str) -> str:
    return ("chassis: {model: cDAQ-9174}\nmodules: []\nsample_rate_hz: 2000\nchannels:\n" + channels)


def test_unknown_signal_is_named():
    text = _cfg("  - {name: a, signal: ru_accel_q, physical_channel: M/ai0, sensor: s, measurement: voltage,"
                " range: [-1, 1]}\n")
    with pytest.raises(ConfigError, match=r"my.yaml: channels\[0\] \(a\).signal: expected one of .*ru_accel_q"):
        DaqConfig.from_text(text, "my.yaml")


def test_missing_key_and_duplicate_are_named():
    with pytest.raises(ConfigError, match=r"channels\[0\]: missing required key\(s\) \['sensor'\]"):
        DaqConfig.from_text(_cfg("  - {name: a, signal: p_ru, physical_channel: M/ai0, measurement: current,"
                                 " range: [0, 0.02]}\n"), "my.yaml")
    dup = "  - {name: a, signal: p_ru, physical_channel: M/ai0, sensor: s, measurement: current, range: [0, 0.02]}\n"
    with pytest.raises(ConfigError, match="used twice"):
        DaqConfig.from_text(_cfg(dup + dup), "my.yaml")


def test_channel_lookup_lists_known_names(repo):
    cfg = DaqConfig.from_file(repo / "daq_configs" / "plotdrill.yaml")
    with pytest.raises(LookupNameError, match="known: .*pot_boom_sf"):
        cfg.channel("nope")
