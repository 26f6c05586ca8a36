"""``drillrig demo``: the main job on the embedded default, end to end, ending with where the output is.

The story a test engineer follows, each step the same command a user would type:

1. acquire a run from the simulated cDAQ-9174 (the real ``nidaqmx`` client over gRPC);
2. process it (calibrate, decimate, gravity-correct, trim, analyse) and draw its figures;
3. compare it with the simulator run at the same conditions over several terrain seeds;
4. diagnose the bundled hidden-effect runs: which missing effect explains the misfit;
5. compare again with the winning effect switched on, and watch the error fall;
6. the thesis-style report over those runs.

It runs from an installed package in any directory: the DAQ config and calibrations are the
packaged ones, and the hidden-effect dataset is ``sample_data/hidden_a`` of the working
directory or of the source checkout when ``make sample-data`` made it (and the current model
did), else it is simulated into ``OUT/sample_data/`` once (about a minute on two cores).
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from drillrig.errors import DrillrigError

HIDDEN_DATASET = "hidden_a"  # neutral name: which effect is hidden lives only in its truth.json
KEY_SIGNALS = ("ru_accel_z", "sf_accel_z", "boom_accel_z", "pw_force")


def hidden_dataset(out: Path) -> Path:
    """The directory of the hidden-effect dataset, simulated into ``out/sample_data`` if none is at hand."""
    from drillrig.hidden_data import HIDDEN_DATASETS, dataset_complete, write_hidden_dataset

    spec = next(s for s in HIDDEN_DATASETS if s.name == HIDDEN_DATASET)
    places = [Path.cwd(), Path(__file__).resolve().parents[2], out]   # cwd, a source checkout, an earlier demo
    for place in places:
        if dataset_complete(place / "sample_data" / HIDDEN_DATASET, spec):
            return place / "sample_data" / HIDDEN_DATASET
    print(f"  simulating the {HIDDEN_DATASET} dataset into {out / 'sample_data'} (once)", flush=True)
    write_hidden_dataset(out / "sample_data", spec)
    return out / "sample_data" / HIDDEN_DATASET


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the whole story on the embedded default")
    p.add_argument("--out", default="demo_output", metavar="DIR", help="output directory (default demo_output)")
    p.add_argument("--duration", type=float, default=40.0, metavar="S", help="acquisition length (s)")
    p.add_argument("--seeds", type=int, default=3, help="terrain seeds in the model ensemble")
    p.set_defaults(func=run)


def _step(n: int, total: int, text: str) -> None:
    print(f"\n=== [{n}/{total}] {text}", flush=True)


def _cli(argv: list[str]) -> None:
    from drillrig.cli import main

    code = main(argv)
    if code != 0:
        raise DrillrigError(f"demo: `drillrig {' '.join(argv)}` exited with {code}")


def error_falls(runs: list[str], winner: dict, n_seeds: int, sim_dir: Path) -> None:
    """Per run: log-spectral distance of the key signals, baseline model → model with the winner.

    Seeds differ from the ones diagnose fitted on, so this is a fresh check, not a replay.
    """
    from drillrig.comparison import compare
    from drillrig.comparison.cli import simulate_conditions
    from drillrig.runfile import open_run
    from drillrig.simulation.effects import EffectSpec

    seeds = list(range(100, 100 + n_seeds))
    with_winner = [EffectSpec(winner["effect"], winner["params"])]
    print(f"  {'run':<14}" + "".join(f"{s:>24}" for s in KEY_SIGNALS))
    for path in runs:
        run = open_run(path)
        errors = []
        for label, effects in (("baseline", []), ("winner", with_winner)):
            sims = simulate_conditions(run, effects, seeds, sim_dir / f"{run.run_id}_{label}")
            errors.append(compare(run, sims, signals=list(KEY_SIGNALS)).per_signal["lsd_db"])
        print(f"  {run.run_id:<14}" + "".join(f"{f'{errors[0][s]:.2f} -> {errors[1][s]:.2f} dB':>24}"
                                              for s in KEY_SIGNALS))


def run(args) -> int:
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    acquired = out / "acquired_2p2mps.h5"
    total = 6
    _step(1, total, "acquire from the simulated cDAQ-9174 (nidaqmx over gRPC)")
    _cli(["acquire", "--config", "daq_configs/plotdrill.yaml", "--simulate", "--fast",
          "--duration", str(args.duration), "--speed", "2.2", "--pressure", "5500", "--depth", "25",
          "--notes", "drillrig demo", "--quiet", "--overwrite", "--out", str(acquired)])
    _step(2, total, f"process {acquired.name}")
    _cli(["process", str(acquired), "--plot", str(out / "figures")])
    _step(3, total, "compare with the model at the same conditions")
    _cli(["compare", str(acquired), "--sim", "--seeds", str(args.seeds), "--signals", *KEY_SIGNALS,
          "--json", str(out / "compare_acquired.json"),
          "--report", str(out / "compare_acquired")])
    hidden = hidden_dataset(out)
    runs = sorted(str(p) for p in hidden.glob("*.h5"))
    work = out / HIDDEN_DATASET
    work.mkdir(exist_ok=True)
    copies = []
    for r in runs:  # processing writes into a run: keep the bundled samples pristine
        dst = work / Path(r).name
        shutil.copyfile(r, dst)
        copies.append(str(dst))
    _step(4, total, f"diagnose the {len(copies)} runs of {HIDDEN_DATASET} (the effect is hidden from drillrig)")
    diag_json = out / "diagnosis.json"
    _cli(["diagnose", *copies, "--json", str(diag_json), "--report", str(out / "diagnosis")])
    ranking = json.loads(diag_json.read_text())["ranking"]
    winner = ranking[0]
    spec = winner["effect"] + (":" + ",".join(f"{k}={v:.6g}" for k, v in winner["params"].items())
                               if winner["params"] else "")
    _step(5, total, f"compare each run with the baseline model and with the winner, {spec}")
    error_falls(copies, winner, args.seeds, out / "simulations")
    _step(6, total, "thesis-style report over the runs")
    _cli(["report", *copies, "--out", str(out / "report")])
    truth = json.loads((hidden / "truth.json").read_text())
    print(f"\nDiagnosis ranked {winner['effect']!r} first (significant: {winner['significant']}); "
          f"the dataset's hidden effect was {truth['effect']!r}.")
    print(f"\nDone. Everything is under {out}:\n"
          f"  figures of the acquired run: {out / 'figures'}\n"
          f"  model vs measurement report: {out / 'compare_acquired' / 'index.html'}\n"
          f"  diagnosis report:            {out / 'diagnosis' / 'index.html'}\n"
          f"  thesis-style report:         {out / 'report' / 'index.html'}")
    return 0
