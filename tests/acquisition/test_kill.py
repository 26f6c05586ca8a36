"""``kill -9`` mid-run: the file opens and holds every sample up to the last flush (at most 1 s old)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from acqhelpers import CONFIG
from drillrig.runfile import open_run

FS = 2000.0


def test_kill_9_mid_run_leaves_a_readable_file_with_all_but_the_last_second(tmp_path):
    path = tmp_path / "killed.h5"
    cmd = [sys.executable, "-m", "drillrig.cli", "acquire", "--config", str(CONFIG), "--simulate",
           "--duration", "60", "--speed", "2.2", "--pressure", "5500", "--depth", "25", "--out", str(path)]
    p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True)
    try:
        deadline = time.monotonic() + 30
        for line in p.stderr:                      # the first status line comes once samples flow
            if "samples/channel" in line or time.monotonic() > deadline:
                break
        t_start = time.monotonic()
        time.sleep(4.0)
        elapsed = time.monotonic() - t_start
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == -signal.SIGKILL
    run = open_run(path)
    counts = {ch: run.raw_stats(ch).n_samples for ch in run.raw_channels}
    assert len(counts) == 17
    print(f'killed after {elapsed:.2f} s: {min(counts.values())}..{max(counts.values())} samples/channel')
    assert min(counts.values()) >= (elapsed - 1.5) * FS, counts
    assert max(counts.values()) <= (elapsed + 1.0) * FS
    assert run.events["kind"].iloc[0] == "daq_start"
