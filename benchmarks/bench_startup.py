"""Start-up time of the `drillrig` command: `drillrig --help` and every `drillrig CMD --help`, median of 5 runs each,
what `python -X importtime` says is left in `drillrig --help` (goal, issue 11: under 0.5 s), and a 40-s
`drillrig simulate` end to end as a user runs it (a fresh process, the file written; the first run after an
install compiles the kernels, the rest use the cache) as a ratio to real time (goal, issue 25: at least 50x
with a warm cache on a quiet machine), beside the floor the libraries set: a fresh process that imports what
the simulate path must (numpy, h5py, scipy.signal for the terrain filter, the sensors' resampling and the
Welch PSD; numba) and makes one call of a cached ``@njit`` function (numba's first dispatch in a process
initialises its target, whatever the function).

    .venv/bin/python benchmarks/bench_startup.py [--repeat 5] [--duration 40]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = Path(sys.executable).with_name("drillrig.exe" if os.name == "nt" else "drillrig")

def _commands() -> list[list[str]]:
    from drillrig.cli import COMMANDS

    return [["--help"], *([name, "--help"] for name in COMMANDS)]


def wall_s(argv: list[str], repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([str(EXE), *argv], check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return times


def importtime_top(n: int = 8) -> list[tuple[int, str]]:
    """The modules with the largest cumulative import time (us) in `drillrig --help`."""
    code = "import sys\nfrom drillrig.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass"
    err = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True).stderr
    rows = []
    for line in err.splitlines():
        if line.startswith("import time:") and "|" in line and "cumulative" not in line:
            _, cum, name = line.split("|")
            rows.append((int(cum), name.rstrip()))
    return sorted(rows, reverse=True)[:n]


def simulate_end_to_end(duration_s: float, repeat: int) -> tuple[float, list[float]]:
    """Wall time (s) of ``drillrig simulate --duration D --out …`` in a fresh process: the first run, then
    ``repeat`` more (the kernel cache warm)."""
    with tempfile.TemporaryDirectory() as tmp:
        times = []
        for i in range(repeat + 1):
            t0 = time.perf_counter()
            subprocess.run([str(EXE), "simulate", "--speed", "2.2", "--pressure", "5500", "--depth", "25",
                            "--duration", f"{duration_s:g}", "--seed", str(i),
                            "--out", str(Path(tmp) / f"run{i}.h5")], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            times.append(time.perf_counter() - t0)
    return times[0], times[1:]


FLOOR_KERNEL = """from numba import njit


@njit(cache=True)
def total(x):
    s = 0.0
    for v in x:
        s += v
    return s
"""
FLOOR_RUN = "import numpy as np, h5py, scipy.signal\nimport floor_kernel\nfloor_kernel.total(np.ones(3))"


def library_floor_s(repeat: int) -> float:
    """Best wall time (s) of a fresh process importing the simulate path's libraries and calling a cached kernel."""
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "floor_kernel.py").write_text(FLOOR_KERNEL)
        times = []
        for _ in range(repeat + 1):           # the first compiles and caches
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", FLOOR_RUN], cwd=tmp, check=True)
            times.append(time.perf_counter() - t0)
    return min(times[1:])


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg") else "n/a"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--duration", type=float, default=40.0, help="steady seconds of the end-to-end simulate")
    args = ap.parse_args()
    print(f"load average {_load()}; {EXE}")
    for argv in _commands():
        t = wall_s(argv, args.repeat)
        print(f"  drillrig {' '.join(argv):<18} median {statistics.median(t):.3f} s  (min {min(t):.3f}, n={len(t)})")
    print("  drillrig --help, largest cumulative imports (python -X importtime):")
    for cum_us, name in importtime_top():
        print(f"    {cum_us / 1000:7.1f} ms  {name}")
    first, warm = simulate_end_to_end(args.duration, min(args.repeat, 3))
    best = min(warm)
    print(f"  drillrig simulate --duration {args.duration:g} end to end: first {first:.2f} s, warm best {best:.2f} s "
          f"(median {statistics.median(warm):.2f}) = {args.duration / best:.0f}x real time "
          f"(load {_load()} on {os.cpu_count()} cores)")
    floor = library_floor_s(min(args.repeat, 3))
    print(f"  the libraries' floor (numpy, h5py, scipy.signal, numba and one cached kernel call in a fresh process): "
          f"{floor:.2f} s, so at most {args.duration / floor:.0f}x for a {args.duration:g}-s run; drillrig's own "
          f"share of the warm run {best - floor:.2f} s")


if __name__ == "__main__":
    main()
