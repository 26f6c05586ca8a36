"""Simulator speed: one 60 s run on one core, and the 16-condition field matrix on all cores.

    .venv/bin/python benchmarks/bench_simulate.py [--jobs 2]
"""
from __future__ import annotations

import argparse
import os
import time

from drillrig.simulation import Conditions, simulate, simulate_many, test_matrix


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per run (incl. settle)")
    a = ap.parse_args()
    simulate(Conditions(2.2, 5500, 25, 2.0, 0))          # warm the numba cache and the per-parameter-set tables
    dur = a.duration - 4.0                                # 4 s settle + steady window
    t = time.perf_counter()
    r = simulate(Conditions(2.2, 5500, 25, dur, 1))
    wall = time.perf_counter() - t
    sim_s = r.t_s.size * r.dt_s
    print(f"one run: {sim_s:.0f} s simulated in {wall:.2f} s wall = {sim_s / wall:.0f}x real time "
          f"(dt {r.dt_s * 1e3:g} ms, one core)")
    t = time.perf_counter()
    rs = simulate_many(test_matrix(duration_s=dur, seed=1), n_jobs=a.jobs)
    wall = time.perf_counter() - t
    print(f"16-condition matrix: {len(rs)} x {sim_s:.0f} s in {wall:.1f} s wall on {a.jobs} processes "
          f"= {len(rs) * sim_s / wall:.0f}x real time in aggregate")


if __name__ == "__main__":
    main()
