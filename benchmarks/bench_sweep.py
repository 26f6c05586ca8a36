"""Sweep throughput (runs per minute) on 1 and 2 local Dask workers, and the scaling efficiency.

The study is the thesis test matrix (16 runs) with 30 s steady windows.  Each worker count runs
on a cluster started and warmed up beforehand (one run per worker to load the numba cache), so
the figures are steady throughput; the cluster start-up is printed separately.  Efficiency =
throughput(2) / (2 x throughput(1)).  Serial (no Dask) is the reference.

    .venv/bin/python benchmarks/bench_sweep.py [--duration 30] [--runs 16]
"""
from __future__ import annotations

import argparse
import logging
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def study(duration_s: float, n_runs: int, seed: int):
    from drillrig.studies.study import Study

    speeds = [1.1, 2.2, 3.3, 4.4]
    reps = max(1, n_runs // 16)
    return Study.from_dict({"name": f"bench{seed}", "duration_s": duration_s,
                            "conditions": {"speed_mps": speeds, "pressure_kpa": [5500, 8270], "depth_mm": [25, 50]},
                            "seeds": {"base": seed, "replicates": reps}}, origin="bench")


def timed(s, out: Path, **kw) -> tuple[float, int]:
    from drillrig.studies.study import run_study

    t = time.perf_counter()
    res = run_study(s, out, progress=False, **kw)
    return time.perf_counter() - t, len(res.table)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=30.0, help="steady window per run (s)")
    ap.add_argument("--runs", type=int, default=16, help="runs per measurement (multiple of 16)")
    args = ap.parse_args()
    from dask.distributed import LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        timed(study(5.0, 16, 998), tmp / "warm", workers=0)   # numba cache and imports in this process
        t_serial, n = timed(study(args.duration, args.runs, 1), tmp / "serial", workers=0)
        rate = {0: 60 * n / t_serial}
        for w in (1, 2):
            t0 = time.perf_counter()
            with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None,
                              silence_logs=logging.ERROR) as cluster:
                t_start = time.perf_counter() - t0
                timed(study(5.0, 16, 500 + w), tmp / f"warm{w}", scheduler=cluster.scheduler_address)
                t, n = timed(study(args.duration, args.runs, 10 + w), tmp / f"w{w}",
                             scheduler=cluster.scheduler_address)
            rate[w] = 60 * n / t
            print(f"{w} worker(s): {n} runs of {args.duration:g} s in {t:.1f} s = {rate[w]:.1f} runs/min "
                  f"(cluster start {t_start:.1f} s)")
    print(f"serial (no Dask): {rate[0]:.1f} runs/min")
    print(f"scaling efficiency 2 workers: {rate[2] / (2 * rate[1]):.0%}  (speed-up {rate[2] / rate[1]:.2f}x)")


if __name__ == "__main__":
    main()
