"""Each injected fault ends in the expected event or error, with the data before it intact."""
from __future__ import annotations

import numpy as np
import pytest

from drillrig.acquisition.backend import DaqmxBackend
from drillrig.acquisition.recorder import Recorder, RecordingError
from drillrig.acquisition.simdaq import Fault
from drillrig.runfile import open_run

from acqhelpers import META, expected_raw, resting_signals

FS = 2000.0


def _record(hw, cals, start_sim, tmp_path, faults, duration_s=6.0, read_timeout_s=2.0, realtime=False):
    signals = resting_signals(hw, cals)
    sim = start_sim(hw, signals, faults=[Fault.parse(f) for f in faults], realtime=realtime)
    path = tmp_path / "run.h5"
    res = Recorder(hw, cals, DaqmxBackend(hw, sim.address, read_timeout_s=read_timeout_s), path, META,
                   duration_s=duration_s).run()
    return res, open_run(path), signals


def _events(run, kind):
    ev = run.events
    return ev[ev["kind"] == kind]


def _assert_intact_before(hw, run, signals, n_before):
    want = expected_raw(hw, signals, n_before)
    for i, ch in enumerate(hw.channels):
        np.testing.assert_array_equal(run.raw(ch.name).data[:n_before], want[i], err_msg=ch.name)


@pytest.mark.parametrize("fault, channel, kind, lag_s", [
    ("loop_break:p_ru@3", "p_ru", "loop_break", 0.1),        # seen in the block it starts in
    ("over_range:ru_accel_z@3", "ru_accel_z", "over_range", 0.1),
    ("flat:pot_wa_1@3", "pot_wa_1", "flat_line", 1.1),       # needs a second of no change to be sure
])
def test_sensor_faults_become_events_naming_the_channel(hw, cals, start_sim, tmp_path, fault, channel, kind, lag_s):
    res, run, signals = _record(hw, cals, start_sim, tmp_path, [fault])
    assert res.stopped_by == "duration"                  # a sensor fault does not stop the run
    ev = _events(run, kind)
    assert len(ev) == 1 and ev["message"].iloc[0].startswith(channel)
    assert 3.0 - 0.1 <= ev["t_s"].iloc[0] <= 3.0 + lag_s
    _assert_intact_before(hw, run, signals, int(3.0 * FS))
    x = run.raw(channel).data[int(3.0 * FS):]
    if kind == "loop_break":
        assert np.all(x == 0.0)                          # the open 4-20 mA loop reads 0 mA
    elif kind == "over_range":
        assert np.allclose(x, 10.4 - 20.8 / 2 ** 16)     # the NI-9220's top code
    else:
        assert np.ptp(x) == 0.0
    assert len(run.raw(channel).data) == int(6.0 * FS)


@pytest.mark.parametrize("fault, code, kind", [("overflow@4", -200279, "overflow"),
                                               ("device_removed@4", -201003, "device_removed"),
                                               ("stall@4", -200284, "timeout")])
def test_device_faults_stop_the_run_with_the_daqmx_error_and_keep_what_came_before(hw, cals, start_sim, tmp_path,
                                                                                  fault, code, kind):
    res, run, signals = _record(hw, cals, start_sim, tmp_path, [fault], read_timeout_s=0.3)
    assert res.stopped_by == "daq_error"
    assert str(code) in res.error and kind in res.error
    ev = _events(run, "daq_error")
    assert len(ev) == 1 and ev["message"].iloc[0].startswith(f"{code} {kind}")
    n = int(4.0 * FS)                                    # blocks of 0.1 s: the fault falls on a block boundary
    assert ev["sample_index"].iloc[0] == n
    for ch in hw.channels:
        assert run.raw_stats(ch.name).n_samples == n
    _assert_intact_before(hw, run, signals, n)
    assert _events(run, "daq_stop")["sample_index"].iloc[0] == n


def test_the_recorder_tells_the_daqmx_errors_apart_by_nidaqmx_codes():
    from nidaqmx.error_codes import DAQmxErrors

    from drillrig.acquisition.backend import BUFFER_OVERFLOW, DEVICE_GONE, READ_TIMEOUT, classify_daq_error

    for kind, names in (("overflow", BUFFER_OVERFLOW), ("device_removed", DEVICE_GONE), ("timeout", READ_TIMEOUT)):
        for name in names:
            assert classify_daq_error(DAQmxErrors[name].value) == kind, name
    # the codes the recorder has always told apart, as numbers
    assert {c: classify_daq_error(c) for c in (-200279, -200222, -200613, -200283, -201003, -200324, -50405,
                                               -88709, -88705, -200284, -200077, -200473)} == {
        -200279: "overflow", -200222: "overflow", -200613: "overflow", -200283: "overflow",
        -201003: "device_removed", -200324: "device_removed", -50405: "device_removed", -88709: "device_removed",
        -88705: "device_removed", -200284: "timeout", -200077: "daq_error", -200473: "daq_error"}


def test_not_enough_disk_space_refuses_to_start_before_creating_the_file(hw, cals, start_sim, tmp_path, monkeypatch):
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage(10**9, 10**9 - 10**6, 10**6))   # 1 MB free
    sim = start_sim(hw, {})
    path = tmp_path / "run.h5"
    with pytest.raises(RecordingError, match=r"1 MB free, a 60 s run needs about 21 MB .*and 4 MB kept free"):
        # 17 channels x 2000 S/s x 60 s x 8 bytes = 16.3 MB, plus 5 % overhead, plus the 4 MB margin
        Recorder(hw, cals, DaqmxBackend(hw, sim.address), path, META, duration_s=60.0).run()
    assert not path.exists()
