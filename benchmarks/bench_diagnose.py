"""Wall time of ``diagnose`` over the 4 runs of a hidden-effect dataset x every candidate effect,
with the default settings (2 seeds, 20 s cap, 5-point grid + 2 refinements, 2 processes),
and where the time goes.

    .venv/bin/python benchmarks/bench_diagnose.py [--dataset hidden_a] [--jobs 2]
"""
from __future__ import annotations

import argparse
import tempfile
import time

from drillrig.comparison.diagnose import diagnose
from drillrig.hidden_data import HIDDEN_DATASETS, write_hidden_dataset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default="hidden_a")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        runs = write_hidden_dataset(tmp, next(s for s in HIDDEN_DATASETS if s.name == a.dataset))   # raw runs
        t_make = time.perf_counter() - t
        t = time.perf_counter()
        diag = diagnose(runs, n_jobs=a.jobs)
        wall = time.perf_counter() - t
    print(f"(made the {len(runs)} raw runs of {a.dataset} in {t_make:.1f} s, not counted below)")
    tm = diag.timing
    print(diag.table())
    print(f"\ndiagnose, {len(diag.runs)} runs x {len(diag.ranking)} candidates: {wall:.1f} s wall on {a.jobs} processes")
    print(f"  processing the raw runs   {tm['processing_s']:6.1f} s")
    print(f"  simulations               {tm['simulation_s']:6.1f} s  ({tm['n_simulations']} runs in "
          f"{tm['n_evaluations']} evaluations, {tm['simulation_s'] / max(tm['n_simulations'], 1):.2f} s wall each)")
    print(f"  model spectra and errors  {tm['spectra_s']:6.1f} s")
    rest = wall - tm["processing_s"] - tm["simulation_s"] - tm["spectra_s"]
    print(f"  peaks, fits, the rest     {rest:6.1f} s")
    for name, c in tm["per_candidate"].items():
        print(f"    {name:<28} {c['wall_s']:6.1f} s  {c['n_evaluations']} evaluations, {c['n_simulations']} simulations")


if __name__ == "__main__":
    main()
