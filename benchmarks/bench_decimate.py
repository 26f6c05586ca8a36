"""Decimation kernel speed: 20 channels x 10 min at 2 kS/s to 100 Hz, default and thesis30 designs.

    .venv/bin/python benchmarks/bench_decimate.py
"""
import time

import numpy as np

from drillrig.processing.filters import decimate, design_decimation

FS_IN = 2000.0


def main() -> None:
    x = np.random.default_rng(2).standard_normal((20, 1_200_000))
    for design in ("default", "thesis30"):
        t = time.perf_counter()
        d = design_decimation(FS_IN, 100.0, design=design)
        t_design = time.perf_counter() - t
        decimate(x[:, :10_000], FS_IN, design=d)
        best = min(_timed(lambda d=d: decimate(x, FS_IN, design=d)) for _ in range(3))
        print(f"{design:>8}: design {t_design:.2f} s, decimate 20 x 1.2 M samples {best:.2f} s "
              f"({x.size / best / 1e6:.0f} M samples/s); stages {[s.factor for s in d.stages]}, "
              f"alias rejection {d.alias_attenuation_db:.1f} dB")


def _timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
