"""Calibrate the plot-drill model on the thesis' field results, diagnose what it still misses,
and write the packaged calibrated parameter set and models file.

1. The spread of one run of every statement, from 8 runs per condition of the baseline
   (``estimate_spread``): the model's standard errors in the calibration, fixed weights.
2. ``calibrate`` with the reference's calibration statements as the target (Fig. 4.5 variance
   changes and Fig. 4.9 force changes of §4.3.1, and the lines of known length) over the marked
   baseline parameters that act on the row unit — the rest (boom, subframe, walking-axle and tail
   tires, field soil) hardly move the row-unit variance or the packer force and would only cost
   Jacobian columns — jointly with the measurement's own unknowns: a ground-speed factor at each
   set speed and the load cell's gain (the reference's ``ground_speed`` and ``instruments``).
3. ``diagnose_reference`` on the calibrated set: which library effect (or pair) removes what the
   calibrated baseline still misses on the calibration statements, with a family-wise threshold
   measured on replicates, each judged on the held-out validation statements.
4. Writes ``sim/plotdrill_thesis_calibrated.yaml`` (fitted values with their uncertainty and the
   calibration record as its header), ``references/thesis_models.yaml`` (baseline, calibrated,
   calibrated + the best effect; the calibrated models with the fitted ground speeds and gain as
   their ``measurement``) and ``references/thesis_diagnosis.json`` into the package data.

    python analysis/thesis_calibration.py [--workers 2] [--seeds 2] [--max-duration 60] [--work DIR]
        [--baseline sim/plotdrill_field.yaml]

With ``--baseline`` other than the packaged ``sim/plotdrill.yaml`` (the field physics of
``sim/plotdrill_field.yaml``, say) the same steps calibrate and diagnose that baseline, and the
calibrated set, the diagnosis and a models file go to ``--work`` (``calibrated.yaml``,
``diagnosis.json``, ``models.yaml``) instead of the package data; judge them with
``drillrig compare --reference thesis --models WORK/models.yaml``.

Resumable: the spread and the calibration, once made, are read back from ``--work``.
``--diagnose-only`` keeps the packaged calibrated set and its calibration record and runs step 3 again.

Then ``drillrig compare --reference thesis --report thesis_report/`` judges the three models.
"""
from __future__ import annotations

import argparse
import copy
import datetime
import json
import shlex
import sys
from pathlib import Path

import yaml

from drillrig.comparison.calibrate import calibrate
from drillrig.diagnosis import diagnose_reference
from drillrig.reference.evaluate import RunSpread
from drillrig.reference.measurement import MeasurementParameters
from drillrig.reference.models import models_description
from drillrig.reference.schema import load_reference
from drillrig.reference.target import ReferenceTarget, estimate_spread
from drillrig.simulation.parameters import Parameters
from drillrig.utils.resources import data_dir, resolve

PARAMS = ["masses.row_unit_kg", "tires.packer.stiffness_n_per_m", "tires.packer.damping_ns_per_m",
          "soil.tilled.n", "soil.tilled.kphi", "terrain.feedback_fraction", "row_unit.link_viscous_nms_per_rad"]
CALIBRATED = "sim/plotdrill_thesis_calibrated.yaml"
PACKAGED_BASELINE = "sim/plotdrill.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=2, help="common terrain seeds of the fits")
    ap.add_argument("--spread-seeds", type=int, default=8)
    ap.add_argument("--max-duration", type=float, default=60.0)
    ap.add_argument("--work", default="thesis_calibration", help="where the intermediate records go")
    ap.add_argument("--data", default=str(data_dir()), help="the data directory to write into (the checkout's top)")
    ap.add_argument("--baseline", default=PACKAGED_BASELINE,
                    help="the parameter set to calibrate (a path or a packaged name); other than the packaged one, "
                         "every output goes to --work")
    ap.add_argument("--diagnose-only", action="store_true",
                    help="keep the packaged calibrated set (and --work's calibration.json) and diagnose it again")
    a = ap.parse_args()
    work, data = Path(a.work), Path(a.data)
    command = shlex.join(["python", "analysis/thesis_calibration.py", *sys.argv[1:]])
    work.mkdir(parents=True, exist_ok=True)
    seeds = tuple(range(a.seeds))
    packaged = a.baseline == PACKAGED_BASELINE
    baseline = str(resolve(a.baseline, what="parameter set").resolve())     # a models file elsewhere finds it

    out = data / CALIBRATED if packaged else work / "calibrated.yaml"
    calibration_record = work / "calibration.json"
    if not a.diagnose_only:                               # spread, then calibration
        spread_file = work / "spread_baseline.json"
        if spread_file.exists():
            spread = RunSpread.from_json(json.loads(spread_file.read_text()))
        else:
            spread = estimate_spread("thesis", parameter_set=baseline, seeds=a.spread_seeds,
                                     max_duration_s=a.max_duration, workers=a.workers, cache_dir=work)
            spread_file.write_text(json.dumps(spread.to_json()))
        print(f"spread of one run from {spread.n_seeds} seeds per condition: {spread_file}")

        if calibration_record.exists() and out.exists():                 # resume: the calibration is done
            print(f"calibrated parameter set (made earlier): {out}")
        else:
            target = ReferenceTarget("thesis", set="calibration", max_duration_s=a.max_duration, spread=spread,
                                     parameter_set=baseline)
            cal = calibrate(target, PARAMS, parameter_set=baseline, seeds=seeds, workers=a.workers, progress=True)
            print(cal.table())
            cal.write_json(calibration_record)
            cal.write(out)
            note = (f"# Made by analysis/thesis_calibration.py on {datetime.date.today()}: {a.baseline} calibrated on "
                    f"the thesis' "
                    f"calibration statements (references/thesis_measured.yaml, set: calibration), {len(seeds)} common "
                    f"terrain seeds, runs of {a.max_duration:g} s, the model's standard errors from the spread of "
                    f"{spread.n_seeds} baseline runs per condition, with a ground-speed factor at each set speed and "
                    f"the load cell's gain (target:*).  The validation statements were not used.\n"
                    f"# command: {command}\n")
            out.write_text(note + out.read_text().replace(str(data) + "/", ""))   # packaged names, no machine paths
            print(f"calibrated parameter set: {out}")

    # the ground speeds and the load cell's gain fitted with the calibrated set: the calibrated models are
    # judged and diagnosed with them
    measurement = MeasurementParameters.from_calibration(load_reference("thesis"), calibration_record) \
        if calibration_record.exists() else None
    diag_file = data / "references" / "thesis_diagnosis.json" if packaged else work / "diagnosis.json"
    diag = diagnose_reference("thesis", parameter_set=Parameters.load(out), params=PARAMS, seeds=seeds,
                              max_duration_s=a.max_duration, spread_seeds=a.spread_seeds, workers=a.workers,
                              max_effects=2, measurement=measurement)
    print(diag.table())
    record = {**diag.to_json(), "command": command}
    record["parameter_set"] = CALIBRATED if packaged else str(out)     # the packaged name, no machine path
    diag_file.write_text(json.dumps(record, indent=1, allow_nan=False, ensure_ascii=False))
    print(f"diagnosis: {diag_file}")

    fitted = {} if measurement is None else {
        k: {"value": float(f"{v:.5g}"), **({"uncertainty": float(f"{measurement.uncertainty[k]:.2g}")}
                                          if k in measurement.uncertainty else {})}
        for k, v in measurement.values.items()}
    calibrated_path = f"../{CALIBRATED}" if packaged else out.name     # relative to the models file
    models = [{"label": "baseline", "parameter_set": f"../{PACKAGED_BASELINE}" if packaged else baseline,
               "note": f"{a.baseline}, at the set speeds and the load cell's nominal gain"},
              {"label": "calibrated", "parameter_set": calibrated_path,
               **({"measurement": fitted} if fitted else {}),
               "note": "fitted to the calibration statements (Fig. 4.5 variance changes, Fig. 4.9 force changes, the "
                       "lines of known length) with the ground speed at each set speed and the load cell's gain"}]
    ranked = diag.selected or [diag.ranking[0].effect_spec]
    # the baseline refitted jointly with the last effect selected (with the earlier ones on)
    best = next((c for rnd in reversed(diag.rounds) for c in rnd if c.effect == ranked[-1][0] and c.confirmed),
                None) or next(c for c in diag.ranking if c.effect == ranked[-1][0])
    label = "calibrated + " + " + ".join(n for n, _ in ranked)
    overrides = {k: float(f"{v:.6g}") for k, v in best.baseline_values.items()}
    verdict = ("significant and confirmed by simulation" if diag.selected else
               "best ranked; significant on the linearised fit but NOT confirmed by simulation" if best.significant
               else "best ranked, not significant")
    models.append({"label": label, "parameter_set": calibrated_path, "overrides": overrides,
                   **({"measurement": copy.deepcopy(fitted)} if fitted else {}),     # no YAML alias of the first
                   "effects": [{"name": n, "params": {k: float(f"{v:.6g}") for k, v in p.items()}} for n, p in ranked],
                   "note": f"{verdict} in the diagnosis (references/thesis_diagnosis.json); baseline refitted with it"})
    header = ("# The models `drillrig compare --reference thesis` judges side by side: the gain from each step.\n"
              "# Written by analysis/thesis_calibration.py.\n")
    models_file = data / "references" / "thesis_models.yaml" if packaged else work / "models.yaml"
    description = models_description(models_file) if models_file.exists() else ""   # written by a person: kept
    models_file.write_text(header + yaml.safe_dump({"schema": "drillrig.reference_models", "version": 1,
                                                    "reference": "thesis",
                                                    **({"description": description} if description else {}),
                                                    "models": models}, sort_keys=False, width=100))
    print(f"models: {models_file}")


if __name__ == "__main__":
    main()
