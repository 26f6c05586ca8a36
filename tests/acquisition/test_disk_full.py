"""The disk fills during ``drillrig acquire``: a clean stop, one message, an ``io_error`` event, no unmeasured sample.

The recorder runs as a user runs it, in a child process, and the disk "fills" by a real file-size
limit lowered on that process while it records (``prlimit``, Linux): the same ``EFBIG`` /
``ENOSPC`` path a full disk takes.
"""
from __future__ import annotations

import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from acqhelpers import CONFIG, expected_raw, resting_signals

resource = pytest.importorskip("resource")
if not hasattr(resource, "prlimit"):
    pytest.skip("lowering a running process's file-size limit needs Linux prlimit", allow_module_level=True)


def _flushed(path) -> int:
    try:
        with h5py.File(path, "r", swmr=True) as f:
            return f["raw/p_ru"].shape[0]
    except (OSError, KeyError):
        return 0


@pytest.mark.parametrize("room_mb", [3.0, 0.05])   # inside the 4 MB margin; less than one flush of data
def test_a_disk_filling_up_during_the_run_stops_it_cleanly(hw, cals, start_sim, tmp_path, room_mb):
    signals = resting_signals(hw, cals)
    sim = start_sim(hw, signals, realtime=False)
    path = tmp_path / "full.h5"
    p = subprocess.Popen([sys.executable, "-m", "drillrig.cli", "acquire", "--config", str(CONFIG), "--simdaq",
                          sim.address, "--duration", "600", "--speed", "2.2", "--pressure", "5500", "--depth", "25",
                          "--quiet", "--out", str(path)], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (path.exists() and path.stat().st_size > 2e6 and _flushed(path) > 0):   # data on disk, committed
            assert p.poll() is None and time.monotonic() < deadline, p.stderr.read() if p.poll() is not None else ""
            time.sleep(0.01)
        limit = path.stat().st_size + int(room_mb * 1e6)
        resource.prlimit(p.pid, resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 1, err
    assert "Traceback" not in err and "decrement" not in err and "Segmentation" not in err
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and errors[0].startswith("acquire: error:"), err
    assert "disk nearly full" in errors[0] or "writing failed" in errors[0]
    with h5py.File(path, "r") as f:                  # plain h5py: closed cleanly or repaired
        counts = {k: f["raw"][k].shape[0] for k in f["raw"]}
        n = next(iter(counts.values()))
        assert len(set(counts.values())) == 1 and n > 0
        kinds = [k.decode() for k in f["events/kind"][()]]
        raw = np.vstack([f["raw"][ch.name][()] for ch in hw.channels])
    assert "io_error" in kinds
    np.testing.assert_array_equal(raw, expected_raw(hw, signals, n))   # every sample is one the cDAQ delivered
