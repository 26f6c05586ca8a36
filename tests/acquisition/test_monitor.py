"""Live monitor: health flags from analytic cases, refresh rate on a terminal, status lines without one."""
from __future__ import annotations

import io
import time

import numpy as np

from drillrig.acquisition.monitor import CRITICAL, WARNING, health_flags
from drillrig.acquisition.recorder import default_monitor

V = dict(measurement="voltage", saturation=(-10.4, 10.4), lsb=20.8 / 65536, valid_raw_range=(-4.096, 4.096))
CURRENT = dict(measurement="current", saturation=(0.0, 0.0215), lsb=0.0215 / 65536, valid_raw_range=(0.0038, 0.0205))


def test_health_flags():
    assert health_flags(-1.0, 1.0, full_window=True, **V) == {}
    assert health_flags(1.0, 10.4 - V["lsb"], full_window=True, **V) == {"over_range": CRITICAL}
    assert health_flags(-10.4, 0.0, full_window=True, **V) == {"over_range": CRITICAL}
    assert health_flags(3.0, 4.5, full_window=True, **V) == {"out_of_range": WARNING}
    assert health_flags(2.0, 2.0 + V["lsb"], full_window=True, **V) == {"flat_line": WARNING}   # one code of wiggle
    assert health_flags(2.0, 2.0, full_window=False, **V) == {}          # not yet a second of data
    assert health_flags(0.0, 0.0, full_window=True, **CURRENT) == {"loop_break": CRITICAL}   # open loop, not "flat"
    assert health_flags(0.0035, 0.012, full_window=True, **CURRENT) == {"loop_break": CRITICAL}
    assert health_flags(0.004, 0.012, full_window=True, **CURRENT) == {}
    assert health_flags(0.012, 0.0209, full_window=True, **CURRENT) == {"out_of_range": WARNING}


def _feed(mon, hw, seconds, value_fn):
    n = hw.samples_per_block
    for k in range(int(seconds * hw.sample_rate_hz / n)):
        mon.update(k * n, value_fn(k, n))


def test_engineering_values_and_rms_over_the_last_second(hw, cals):
    mon = default_monitor(hw, cals, stream=io.StringIO(), tty=False)
    i = [c.name for c in hw.channels].index("ru_accel_z")
    cal = cals["cxl25gp1_ru"]
    t = np.arange(int(2 * hw.sample_rate_hz)) / hw.sample_rate_hz
    amp_v = 0.05
    x = np.zeros((len(hw.channels), t.size))
    x[:, :] = 0.01 * np.arange(len(hw.channels))[:, None] + 1.0
    x[i] = 1.0 + amp_v * np.sin(2 * np.pi * 5.0 * t)
    _feed(mon, hw, 2.0, lambda k, n: x[:, k * n:(k + 1) * n])
    v = {v.name: v for v in mon.views()}["ru_accel_z"]
    assert v.units == "m/s^2"
    assert np.isclose(v.rms, cal.gain * amp_v / np.sqrt(2), rtol=1e-3)   # a sine's RMS is A/sqrt(2)
    assert np.isclose(v.maximum, cal.apply(1.0 + amp_v), rtol=1e-4)
    assert np.isclose(v.value, cal.apply(x[i, -1]))


def test_flags_raise_and_clear_as_changes(hw, cals):
    mon = default_monitor(hw, cals, stream=io.StringIO(), tty=False)
    names = [c.name for c in hw.channels]
    good = np.array([np.mean(cals[c.sensor].valid_raw_range) for c in hw.channels])[:, None]
    rng = np.random.default_rng(0)
    block = lambda n: good + 1e-4 * rng.standard_normal((len(names), n))   # noqa: E731
    n = hw.samples_per_block
    assert not [c for c in mon.update(0, block(n)) if c.raised]
    bad = block(n)
    bad[names.index("p_ru")] = 0.0
    changes = mon.update(n, bad)
    assert [(c.channel, c.flag, c.raised, c.sample_index) for c in changes] == [("p_ru", "loop_break", True, n)]
    later = [(k, c) for k in range(2, 13) for c in mon.update(k * n, block(n))]
    # the window holds 10 blocks (1 s): the bad block (k = 1) leaves it when block 11 arrives
    assert [(k, c.channel, c.flag, c.raised) for k, c in later] == [(11, "p_ru", "loop_break", False)]


def test_stale_data_is_flagged(hw, cals):
    mon = default_monitor(hw, cals, stream=io.StringIO(), tty=False, stale_s=0.05)
    mon.update(0, np.full((len(hw.channels), hw.samples_per_block), 0.012))
    time.sleep(0.08)
    c = mon.check_stale()
    assert c is not None and c.flag == "stale" and c.raised
    assert "DATA STALE" in mon.status_line(1.0, 0)


def test_terminal_view_refreshes_at_least_twice_a_second_and_status_lines_come_every_few_seconds(hw, cals):
    tty, pipe = io.StringIO(), io.StringIO()
    mons = [default_monitor(hw, cals, stream=s, tty=t) for s, t in ((tty, True), (pipe, False))]
    for m in mons:
        m.update(0, np.full((len(hw.channels), hw.samples_per_block), 0.012))
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.05:
        for m in mons:
            m.maybe_render(elapsed_s=time.monotonic() - t0, file_bytes=1234567)
        time.sleep(0.01)
    assert mons[0].renders >= 3                       # t = 0 and then at >= 2 Hz
    assert mons[1].renders == 1                       # one status line now, the next in 5 s
    assert "p_frame" in tty.getvalue() and "\x1b[H" in tty.getvalue()
    assert pipe.getvalue().startswith("acquire:") and "1.2 MB" in pipe.getvalue() and "\x1b" not in pipe.getvalue()
