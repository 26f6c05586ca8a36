"""Inputs outside the library: unclaimed, and reported with their frequency or wavelength and size?
(issue 28 §2, "Lines the calibration must not swallow").

For each outside input (``power_plugins``: a vertical force on the boom at 2.6 Hz, beside the boom's
resonance, at two forces; a 1.5 m field undulation at two heights), ``--datasets`` model-made
datasets (four field-like runs at 1.1–4.4 m/s, :func:`drillrig.datasets.hidden.write_hidden_dataset`,
terrain seeds 11000 and up, a nuisance baseline off by up to ±10 %) are diagnosed at small settings
(one model seed, 12-s model runs, a three-candidate family, the calibration free to move the
boom's and the subframe's masses — a resonance it can pull onto the line).  Per dataset:

* **unclaimed** — no library effect selected;
* **located** — an unexplained line of the input's kind at its frequency (fixed force) or wavelength
  (undulation) within 5 %;
* **sized** — that line's force (N) or height (mm) within a factor 1.5 of the input's;
* **swallowed** — the line is marked as taken in by the calibration (said, not scored).

And ``control`` datasets (no input, the same nuisance machines): every line reported on them —
single-run, weak (on the runs together) or taken in by the calibration — is a false alarm; their
share is what the rows above are read against.

Resumable: each dataset's result is cached in ``CACHE/<input>_<i>.json``.

    PYTHONPATH=src .venv/bin/python benchmarks/bench_outside_inputs.py [--cache DIR] [--datasets 10]
        [--workers 1] [--seeds 1] [--independent-model-seeds]
        [--inputs boom_1500n boom_750n undulation_3mm undulation_1p5mm control]

``--seeds 2`` runs the model on two terrain seeds per condition instead of one (the model's spread
halves in power; cached apart).  diagnose's model seeds are 0, 1, … on every dataset, so the
datasets share the model's chance features (a notch in seed 0's boom spectrum at 13 Hz is excess in
every one of them) and their false alarms are not independent; ``--independent-model-seeds`` gives
dataset i the seeds 1000 i, 1000 i + 1, … so the controls are independent trials of the whole
residual.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# the plug-ins are imported by path in the simulation workers too (spawned processes)
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))
sys.path.insert(0, str(HERE))

# name: (effect, params, the line it should make, the size it should be given and its units)
INPUTS = {
    "boom_1500n": ("power_plugins:BoomVibration", {"frequency_hz": 2.6, "force_n": 1500.0},
                   ("fixed_frequency", "frequency_hz", 2.6), (1500.0, "N")),
    "boom_750n": ("power_plugins:BoomVibration", {"frequency_hz": 2.6, "force_n": 750.0},
                  ("fixed_frequency", "frequency_hz", 2.6), (750.0, "N")),
    "undulation_3mm": ("power_plugins:FieldUndulation", {"wavelength_m": 1.5, "amplitude_m": 0.003},
                       ("speed_proportional", "wavelength_m", 1.5), (3.0, "mm")),
    "undulation_1p5mm": ("power_plugins:FieldUndulation", {"wavelength_m": 1.5, "amplitude_m": 0.0015},
                         ("speed_proportional", "wavelength_m", 1.5), (1.5, "mm")),
    # no input: every line reported is a false alarm (the yardstick of the rows above)
    "control": (None, {}, None, None),
}
LINES = ("fixed_frequency", "speed_proportional")
CANDIDATES = ("residue_clumps", "stone_impacts", "furrow_soil_strength")
CALIBRATE = ("masses.boom_kg", "masses.subframe_kg", "masses.row_unit_kg", "tires.packer.stiffness_n_per_m")
SETTINGS = dict(seeds=(0,), max_duration_s=12.0, grid_points=3, bootstrap=20, power_replicates=0, max_effects=1,
                calibrate_params=CALIBRATE, progress=False)


def score(unexplained: list[dict], kind: str, key: str, value: float, size: float, units: str) -> dict:
    """The line of ``kind`` nearest ``value`` in ``key`` among ``unexplained`` (diagnose's JSON rows)
    and whether it is within 5 % and its size within 1.5× of ``size``."""
    rows = [u for u in unexplained if u["kind"] == kind and np.isfinite(u.get(key) or np.nan)]
    if not rows:
        return {"located": False, "sized": False, "swallowed": False, "found": None, "size": None}
    u = min(rows, key=lambda r: abs(r[key] / value - 1))
    est = u.get("input_estimate") or {}
    got = est.get("value") if est.get("units") == units else None
    return {"located": bool(abs(u[key] / value - 1) <= 0.05), "found": float(u[key]), "size": got,
            "sized": bool(got is not None and abs(u[key] / value - 1) <= 0.05 and 1 / 1.5 <= got / size <= 1.5),
            "swallowed": bool(u.get("swallowed_by_calibration")), "text": u.get("text", "")}


def one(name: str, i: int, cache: Path, workers: int, seeds: int = 1, independent_seeds: bool = False) -> dict:
    from drillrig.datasets.hidden import HiddenDataset, draw_nuisance, write_hidden_dataset
    from drillrig.diagnosis import diagnose

    tag = (f"_seeds{seeds}" if seeds > 1 else "") + ("_independent" if independent_seeds else "")
    out = cache / f"{name}_{i}{tag}.json"
    first = 1000 * i if independent_seeds else 0
    model_seeds = tuple(range(first, first + seeds))
    if out.exists():
        return json.loads(out.read_text())
    effect, params, line, size_units = INPUTS[name]
    seed = 11000 + 100 * list(INPUTS).index(name) + 4 * i
    spec = HiddenDataset(f"{name}_{i}", effect, params, first_seed=seed,
                         nuisance=draw_nuisance(np.random.default_rng([seed, 1]), 0.1))
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        runs = write_hidden_dataset(d, spec, workers=workers)
        dg = diagnose(runs, list(CANDIDATES), workers=workers, **{**SETTINGS, "seeds": model_seeds})
    lines = [u for u in dg.unexplained if u["kind"] in LINES]
    found = score(dg.unexplained, *line, *size_units) if line else {"located": False, "sized": False, "found": None,
                                                                    "size": None, "swallowed": False}
    row = {"input": name, "dataset": i, "unclaimed": not dg.selected, "selected": [c.effect for c in dg.selected],
           **found, "lines": len(lines), "weak_lines": sum(bool(u.get("stacked")) for u in lines),
           "swallowed_lines": sum(bool(u.get("swallowed_by_calibration")) for u in lines),
           "line_texts": [u.get("text", "") for u in lines], "wall_s": time.perf_counter() - t}
    out.write_text(json.dumps(row) + "\n")
    return row


def summary(rows: list[dict]) -> None:
    for name in dict.fromkeys(r["input"] for r in rows):
        rs = [r for r in rows if r["input"] == name]
        n = len(rs)
        if INPUTS[name][0] is None:
            any_line = sum(r["lines"] > 0 for r in rs)
            print(f"{name}: {n} datasets; unclaimed {sum(r['unclaimed'] for r in rs) / n:.0%}; a line reported on "
                  f"{any_line} ({sum(r['lines'] for r in rs)} lines, {sum(r['weak_lines'] for r in rs)} weak, "
                  f"{sum(r['swallowed_lines'] for r in rs)} said taken in by the calibration)")
            continue
        frac = {k: sum(r[k] for r in rs) / n for k in ("unclaimed", "located", "sized", "swallowed")}
        sizes = [r["size"] for r in rs if r["size"] is not None]
        print(f"{name}: {n} datasets; unclaimed {frac['unclaimed']:.0%}, located within 5 % {frac['located']:.0%}, "
              f"sized within 1.5x {frac['sized']:.0%} (sizes {', '.join(f'{s:.3g}' for s in sizes)} "
              f"{INPUTS[name][3][1]}, truth {INPUTS[name][3][0]:g}); marked swallowed by the calibration in "
              f"{frac['swallowed']:.0%}")
    print(f"median {np.median([r['wall_s'] for r in rows]) / 60:.1f} min per dataset")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "drillrig_outside_inputs"))
    ap.add_argument("--datasets", type=int, default=10, help="datasets per input")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=1, help="model terrain seeds per condition")
    ap.add_argument("--independent-model-seeds", action="store_true",
                    help="dataset i's model seeds start at 1000 i (independent controls)")
    ap.add_argument("--inputs", nargs="+", default=list(INPUTS), choices=list(INPUTS))
    args = ap.parse_args()
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    rows = []
    for i in range(args.datasets):          # inputs interleaved, so a stopped run has some of each
        for name in args.inputs:
            rows.append(one(name, i, cache, args.workers, args.seeds, args.independent_model_seeds))
            r = rows[-1]
            print(f"  {name} #{i}: {'unclaimed' if r['unclaimed'] else 'claimed by ' + ', '.join(r['selected'])}; "
                  f"line {r['found']} (located {r['located']}), size {r['size']} (sized {r['sized']})"
                  f"{', swallowed' if r['swallowed'] else ''}; {r.get('lines', 0)} lines reported, "
                  f"{r['wall_s']:.0f} s", flush=True)
    summary(rows)


if __name__ == "__main__":
    main()
