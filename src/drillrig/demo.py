"""``drillrig demo``: the whole story on ONE acquired dataset, end to end, ending with where the output is.

A test engineer takes four runs at 1.1, 2.2, 3.3 and 4.4 m/s and asks what the model lacks.  Here
the "field" is the simulator with an effect the baseline model does not have, on a machine whose
masses, tires and soil are some 10 % off the parameter set (a nuisance baseline, as any real
machine is), written as the raw signals its sensors would give (:mod:`drillrig.datasets.fieldlike`).  What
is hidden stays in ``OUT/field/truth.json`` until the end.  Then, each step the command a user
would type:

1. **acquire** every run from the simulated cDAQ-9174, which plays the field's signals back:
   the real nidaqmx client over gRPC (``drillrig acquire --simulate --scenario …``);
2. **process** the acquired runs (calibrate, decimate, gravity-correct, trim, analyse);
3. **compare** each with the baseline model at its conditions: where the model fails;
4. **calibrate** the baseline's uncertain parameters to the four runs;
5. **diagnose** which effect is missing, on the calibrated baseline;
6. **compare again** with diagnose's final model (the baseline refitted with the effect found,
   ``diagnose --out``): the error falls — on the same acquired runs, with terrain seeds the fits
   never saw;
7. the thesis-style report over the runs.

Long steps show a progress bar with an ETA (on a terminal); the whole takes 4–9 minutes on two
cores, depending on the load.
It runs from an installed package in any directory (packaged DAQ config and calibrations).
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from drillrig.utils.errors import DrillrigError
from drillrig.utils.outputs import write_file

KEY_SIGNALS = ("ru_accel_z", "sf_accel_z", "boom_accel_z", "pw_force")
DAQ_CONFIG = "daq_configs/plotdrill.yaml"
# the field: an effect the baseline lacks, on a machine ~10 % off its parameter set
HIDDEN_EFFECT = ("residue_clumps", {"clumps_per_m": 0.8})
NUISANCE = {"masses.boom_kg": 0.08, "masses.row_unit_kg": -0.10, "tires.walking_axle.stiffness_n_per_m": -0.07,
            "tires.packer.stiffness_n_per_m": 0.10, "soil.tilled.kphi": 0.10,
            "row_unit.link_viscous_nms_per_rad": -0.10}
FIELD_SEED = 9400                    # terrain seeds 9400-9403: the fits use 0, 1, the final check 100-102
CHECK_SEEDS = (100, 101, 102)


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the whole story on one acquired dataset (about 6 minutes)",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="demo_output", metavar="DIR", help="output directory (default demo_output)")
    p.add_argument("--steady", type=float, default=24.0, metavar="S", help="steady-state length of each run (s)")
    p.add_argument("--seeds", type=int, default=2, help="terrain seeds per run in calibrate and diagnose (default 2)")
    p.add_argument("--bootstrap", type=int, default=19, help="null data sets for diagnose's threshold (default 19)")
    p.add_argument("--workers", type=int, help="simulation processes (default: all cores)")
    p.set_defaults(func=run)


def _step(n: int, total: int, text: str) -> float:
    print(f"\n=== [{n}/{total}] {text}", flush=True)
    return time.perf_counter()


def _cli(argv: list[str]) -> None:
    from drillrig.cli import main

    print("  $ drillrig " + " ".join(argv), flush=True)
    code = main(argv)
    if code != 0:
        raise DrillrigError(f"demo: `drillrig {' '.join(argv)}` exited with {code}")


def make_field(directory: Path, steady_s: float, workers: int | None) -> list[Path]:
    """The field's four raw runs (the simulator with the hidden effect on the nuisance machine)."""
    from drillrig.datasets.hidden import HiddenDataset, dataset_complete, dataset_runs, write_hidden_dataset

    spec = HiddenDataset(directory.name, HIDDEN_EFFECT[0], HIDDEN_EFFECT[1], first_seed=FIELD_SEED, nuisance=NUISANCE)
    if not dataset_complete(directory, spec):
        write_hidden_dataset(directory.parent, spec, steady_s=steady_s, workers=workers)
    return dataset_runs(directory)


def summary_errors(runs: list[Path], sim_dir: Path, *, parameter_set=None, effects=(), workers=None) -> dict:
    """Per run: the log-spectral distance (dB) of each key signal and their mean, model vs run,
    over :data:`CHECK_SEEDS` (seeds no fit used)."""
    import warnings

    from drillrig.comparison import compare
    from drillrig.comparison.compare import load_spectrum
    from drillrig.comparison.targets import simulate_conditions
    from drillrig.utils.progress import progress

    out = {}
    for path in progress(runs, desc="compare", unit="run"):
        measured = load_spectrum(path)
        sims = simulate_conditions(measured, list(effects), list(CHECK_SEEDS), sim_dir / Path(path).stem, workers,
                                   params=parameter_set)
        with warnings.catch_warnings():
            warnings.simplefilter("error")          # the model runs at the run's own conditions
            lsd = compare(measured, sims, signals=list(KEY_SIGNALS)).per_signal["lsd_db"]
        out[measured.spectrum.run_id] = {**{s: float(lsd[s]) for s in KEY_SIGNALS},
                                         "mean": float(lsd[list(KEY_SIGNALS)].mean())}
    return out


def error_table(columns: dict[str, dict]) -> str:
    """Per run, the mean key-signal LSD under each model of ``columns`` ({label: summary_errors(...)})."""
    labels = list(columns)
    runs = list(next(iter(columns.values())))
    lines = [f"  {'run':<16}" + "".join(f"{lab:>22}" for lab in labels)]
    for r in runs:
        lines.append(f"  {r:<16}" + "".join(f"{columns[lab][r]['mean']:>19.2f} dB" for lab in labels))
    first, last = columns[labels[0]], columns[labels[-1]]
    fell = sum(last[r]["mean"] < first[r]["mean"] for r in runs)
    lines.append(f"  the error fell on {fell} of {len(runs)} runs (mean log-spectral distance of "
                 f"{', '.join(KEY_SIGNALS)})")
    return "\n".join(lines)


def run(args) -> int:
    from drillrig.acquisition.cli import play_back
    from drillrig.datasets.hidden import read_truth
    from drillrig.utils.progress import progress

    t_start = time.perf_counter()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    total = 7
    workers = ["--workers", str(args.workers)] if args.workers else []
    field_dir = out / "field"
    print(f"The field: four runs of a drill whose model is incomplete and ~10 % off, written as raw sensor signals "
          f"into {field_dir} (what it hides is in {field_dir / 'truth.json'}; drillrig does not look).", flush=True)
    field = make_field(field_dir, args.steady, args.workers)

    _step(1, total, "acquire each run from the simulated cDAQ-9174 playing the field back (nidaqmx over gRPC)")
    acquired_dir = out / "acquired"
    acquired_dir.mkdir(exist_ok=True)
    acquired = []
    for f in progress(field, desc="acquire", unit="run"):
        acquired.append(play_back(f, acquired_dir / f.name, daq_config=DAQ_CONFIG))
    runs = [str(p) for p in acquired]
    print(f"  {len(runs)} runs in {acquired_dir}")

    _step(2, total, "process the acquired runs")
    _cli(["process", *runs, "--plot", str(out / "figures")])

    _step(3, total, "compare each run with the baseline model at its conditions: where the model fails")
    _cli(["compare", runs[1], "--sim", "--seeds", "3", "--first-seed", str(CHECK_SEEDS[0]),
          "--sim-dir", str(out / "simulations" / "compare_baseline"),
          "--json", str(out / "compare_baseline.json"), "--report", str(out / "compare_baseline"), *workers])
    baseline = summary_errors(acquired, out / "simulations" / "baseline", workers=args.workers)

    _step(4, total, "calibrate the baseline's uncertain parameters to the four runs")
    calibrated = out / "calibrated.yaml"
    _cli(["calibrate", *runs, "--seeds", str(args.seeds), "--out", str(calibrated),
          "--json", str(out / "calibration.json"), *workers])
    recalibrated = summary_errors(acquired, out / "simulations" / "calibrated", parameter_set=calibrated,
                                  workers=args.workers)

    _step(5, total, "diagnose which effect the calibrated model lacks")
    diag_json, final_yaml = out / "diagnosis.json", out / "final_model.yaml"
    _cli(["diagnose", *runs, "--calibration", str(calibrated), "--seeds", str(args.seeds), "--bootstrap",
          str(args.bootstrap), "--json", str(diag_json), "--report", str(out / "diagnosis"),
          "--out", str(final_yaml), *workers])
    diagnosis = json.loads(diag_json.read_text())
    from drillrig.simulation.effects import EffectSpec

    # diagnose's final model: the baseline refitted with every selected effect at its jointly fitted value
    effects = [EffectSpec(e["effect"], e["params"]) for e in diagnosis.get("selected") or []]
    what = found_text(diagnosis)

    columns = {"baseline model": baseline, "calibrated": recalibrated}
    if effects:
        _step(6, total, f"compare again with diagnose's final model (recalibrated with {what}): the error falls")
        columns["calibrated + effect"] = summary_errors(acquired, out / "simulations" / "with_effect",
                                                        parameter_set=final_yaml, effects=effects,
                                                        workers=args.workers)
        _cli(["compare", runs[1], "--sim", "--seeds", "3", "--first-seed", str(CHECK_SEEDS[0]),
              "--parameter-set", str(final_yaml), *[a for e in effects for a in ("--effect", _spec(e))],
              "--sim-dir", str(out / "simulations" / "compare_with_effect"),
              "--json", str(out / "compare_with_effect.json"), "--report", str(out / "compare_with_effect"), *workers])
    else:
        _step(6, total, "diagnose took no effect (none both significant and not suspect): "
                        "nothing to add; the calibrated baseline is the model")
    print(error_table(columns))
    write_file(out / "errors.json", json.dumps(columns, indent=1) + "\n")

    _step(7, total, "thesis-style report over the runs")
    _cli(["report", *runs, "--out", str(out / "report")])

    truth = read_truth(field_dir)
    print("\n" + verdict(truth, diagnosis))
    print("\nError per run, model vs acquired run (mean log-spectral distance of the key signals, fresh seeds):")
    print(error_table(columns))
    failures = story_failures(truth, diagnosis, columns)
    print(f"\nDone in {(time.perf_counter() - t_start) / 60:.1f} min. Everything is under {out}:\n"
          f"  the acquired runs:            {acquired_dir}\n"
          f"  their figures:                {out / 'figures'}\n"
          f"  model vs measurement, before: {out / 'compare_baseline' / 'index.html'}\n"
          f"  calibration:                  {calibrated}\n"
          f"  diagnosis:                    {out / 'diagnosis' / 'index.html'}\n"
          + (f"  the final model:              {out / 'final_model.yaml'} {_spec_list(effects)}\n" if effects else "")
          + (f"  model vs measurement, after:  {out / 'compare_with_effect' / 'index.html'}\n" if effects else "")
          + f"  thesis-style report:          {out / 'report' / 'index.html'}")
    if failures:
        print("\nThe story does NOT hold (exit 1):\n" + "\n".join(f"  - {f}" for f in failures))
        return 1
    print("\nThe story holds: the hidden effect found first and significant, nothing else taken, the error lower "
          "on every run.")
    return 0


def story_failures(truth: dict, diagnosis: dict, columns: dict[str, dict]) -> list[str]:
    """What of the demo's claim does not hold (empty when it all does): diagnose selects the hidden
    effect first, significant and not suspect, and nothing else; the error of the final model (the last
    column of ``columns``) is below the baseline's (the first) on every run."""
    hidden = truth.get("effect")
    selected = [e["effect"] for e in diagnosis.get("selected") or []]
    out = []
    if hidden and selected[:1] != [hidden]:
        out.append(f"diagnose selected {selected or 'nothing'}, not {hidden} first")
    extra = [e for e in selected if e != hidden]
    if extra:
        out.append(f"diagnose took effect(s) the field does not have: {', '.join(extra)}")
    first, last = columns[next(iter(columns))], columns[list(columns)[-1]]
    worse = [f"{r} ({first[r]['mean']:.2f} → {last[r]['mean']:.2f} dB)" for r in first
             if not last[r]["mean"] < first[r]["mean"]]
    if worse:
        out.append(f"the error did not fall on {', '.join(worse)}")
    return out


def found_text(diagnosis: dict) -> str:
    """The effects diagnose selected, with their fitted main parameter ± its uncertainty."""
    parts = []
    for e in diagnosis.get("selected") or []:
        k = e.get("main_parameter")
        if not k:
            parts.append(e["effect"])
            continue
        unc = f" ± {e['uncertainty']:.2g}" if e.get("uncertainty") is not None else ""
        parts.append(f"{e['effect']} ({k} = {e['params'][k]:.3g}{unc})")
    return ", ".join(parts)


def verdict(truth: dict, diagnosis: dict) -> str:
    """What the field hid against what diagnose found: found (the hidden effect selected first), found
    among others, or not found — said as it is, with the fitted strength beside the hidden one."""
    hidden = truth.get("effect")
    params = ", ".join(f"{k} = {v:g}" for k, v in truth.get("params", {}).items())
    off = ", ".join(f"{k} {v['relative']:+.0%}" for k, v in truth.get("nuisance", {}).items())
    head = (f"The field hid {hidden} ({params})" if hidden else "The field hid no effect") + \
        (f" on a machine off by {off}." if off else ".")
    selected = [e["effect"] for e in diagnosis.get("selected") or []]
    found = found_text(diagnosis) or "no effect taken"
    if hidden is None:
        result = "correct: nothing to add" if not selected else "a FALSE POSITIVE"
    elif selected[:1] == [hidden]:
        result = "FOUND: the hidden effect, ranked first and significant"
    elif hidden in selected:
        result = f"found, but not first (first: {selected[0]})"
    else:
        ranking = diagnosis.get("ranking") or []
        ranked = [c["effect"] for c in ranking]
        if hidden in ranked:
            c = ranking[ranked.index(hidden)]
            worse = c.get("error_after_db", 0) >= c.get("error_before_db", 0)
            why = [w for w, on in (("significant", c.get("significant")), ("suspect", c.get("suspect")),
                                   ("held-out error not lower", worse)) if on]
            rank = f"ranked {ranked.index(hidden) + 1} of {len(ranked)}: {', '.join(why) or 'not significant'}"
        else:
            rank = "not a candidate"
        result = f"NOT FOUND (the hidden effect {rank})"
    lines = [head, f"drillrig found: {found} — {result}."]
    e = next((e for e in diagnosis.get("selected") or [] if e["effect"] == hidden), None)
    k = e and e.get("main_parameter")
    if k and k in truth.get("params", {}):
        fitted, true, unc = e["params"][k], truth["params"][k], e.get("uncertainty")
        n_sd = abs(fitted - true) / unc if unc else float("inf")
        covered = "within" if n_sd <= 2 else "outside"
        lines.append(f"Its strength: fitted {k} = {fitted:.3g}, hidden {true:.3g} ({fitted / true - 1:+.0%}, "
                     f"{covered} twice its stated uncertainty).")
    return "\n".join(lines)


def _spec_list(effects) -> str:
    return " ".join(f"--effect {_spec(e)}" for e in effects)


def _spec(e) -> str:
    from drillrig.simulation.effects import effect_spec_text

    return effect_spec_text(e.name, e.params, digits=6)
