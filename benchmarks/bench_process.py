"""End-to-end `drillrig process` of a 10-minute run of 20 channels at 2 kS/s (24 M samples).

Prints wall time and peak memory (resident set, sampled) against the raw data size.
Goal (issue 2): under 5 s and under 3x the raw data size on a 2-core machine.

    .venv/bin/python benchmarks/bench_process.py [--minutes 10] [--keep DIR]
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def make_run(path: Path, minutes: float) -> int:
    """The plot-drill config plus three spare NI-9220 channels (20 in all), synthetic scenario."""
    import yaml

    from drillrig.calibration import CalibrationSet
    from drillrig.daqconfig import DaqConfig
    from drillrig.resources import packaged
    from drillrig.synthetic import SyntheticScenario, write_raw_run

    data = yaml.safe_load(packaged("daq_configs/plotdrill.yaml").read_text())
    base = next(c for c in data["channels"] if c["name"] == "ru_accel_z")
    for i in range(3):  # spare accelerometers so the run has 20 channels, as in the figure
        data["channels"].append({**base, "name": f"spare_accel_{i}", "signal": "ru_accel_z",
                                 "physical_channel": f"cDAQ1Mod1/ai{13 + i}"})
    cfg_text = yaml.safe_dump(data, sort_keys=False)
    cfg = DaqConfig.from_text(cfg_text, "bench config")
    cal = CalibrationSet.from_directory(packaged("calibrations"))
    scenario = SyntheticScenario(cfg, cal, speed_mps=2.2, pressure_kpa=5500, depth_mm=25,
                                 duration_s=60 * minutes, seed=7)
    write_raw_run(path, scenario, run_id="bench_10min", truth_json=False, compression=None)
    return len(cfg.channels) * int(cfg.sample_rate_hz * 60 * minutes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--keep", metavar="DIR")
    args = ap.parse_args()
    tmp = Path(args.keep or tempfile.mkdtemp())
    tmp.mkdir(parents=True, exist_ok=True)
    run = tmp / "bench_run.h5"
    if not run.exists():
        t = time.perf_counter()
        n = make_run(run, args.minutes)
        print(f"made {run} ({n / 1e6:.1f} M samples) in {time.perf_counter() - t:.1f} s")
    from drillrig.runfile import open_run

    r = open_run(run)
    n = sum(r.raw_stats(c).n_samples for c in r.raw_channels)
    raw_f32 = n * 4  # as stored: float32
    # The real command in a fresh process; peak RSS of that child alone.
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "drillrig.cli", "process", str(run)], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    base = subprocess.run([sys.executable, "-c", "import resource, drillrig.cli, drillrig.processing.pipeline;"
                           "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss*1024)"],
                          capture_output=True, text=True, check=True)
    base_rss = int(base.stdout)
    print(f"raw data: {n / 1e6:.1f} M samples, {raw_f32 / 2**20:.0f} MiB as stored (float32), "
          f"{2 * raw_f32 / 2**20:.0f} MiB as float64; file {run.stat().st_size / 2**20:.0f} MiB")
    print(f"`drillrig process` wall time (fresh process, imports included): {wall:.2f} s")
    print(f"peak RSS: {rss / 2**20:.0f} MiB = {rss / raw_f32:.2f} x raw as stored; "
          f"libraries alone {base_rss / 2**20:.0f} MiB, so processing's own memory is "
          f"{(rss - base_rss) / 2**20:.0f} MiB = {(rss - base_rss) / raw_f32:.2f} x raw")
    if not args.keep:
        os.remove(run)


if __name__ == "__main__":
    main()
