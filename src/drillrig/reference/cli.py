"""``drillrig compare --reference thesis|FILE.yaml``: the model against a measured reference.

Runs the model at every condition the reference needs (the thesis: the 16-condition field
matrix) over ``--seeds`` terrain seeds, as long as the measured runs (``--max-duration``
caps it), on local worker processes or a Dask cluster (``--scheduler``), and prints the
statement-by-statement table; ``--json FILE`` and ``--report DIR`` (HTML with figures) write it.
By default the models of the reference's packaged models file are judged side by side (the
thesis: the baseline, the set calibrated to its calibration statements and the best effect the
diagnosis found on top, so the gain from each step is visible); ``--model LABEL`` picks some,
``--models FILE`` gives another file, ``--parameter-set YAML`` and ``--effect`` judge one model.
"""
from __future__ import annotations

import argparse
import logging

from drillrig.utils.errors import DrillrigError

log = logging.getLogger(__name__)


def _add(group, *flags, **kw) -> None:
    """Add an option unless the command already has it (``--workers`` may be shared with --sim)."""
    try:
        group.add_argument(*flags, **kw)
    except argparse.ArgumentError:
        pass


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("against a measured reference (instead of RUN.h5)")
    _add(g, "--reference", metavar="NAME|FILE",
                   help="judge the model against a reference of summary measurements: 'thesis' (the thesis' field "
                        "results, packaged) or a reference YAML")
    _add(g, "--parameter-set", metavar="YAML", help="the model's parameter set (default: packaged)")
    _add(g, "--max-duration", type=float, metavar="S",
                   help="with --reference: cap each simulated run at S seconds (default: as long as the measured run)")
    _add(g, "--workers", type=int, metavar="N",
                   help="with --reference: local worker processes (default: all cores; 0 = serial)")
    _add(g, "--scheduler", metavar="ADDR", help="with --reference: a Dask scheduler address (tcp://host:8786)")
    _add(g, "--cache", metavar="DIR", help="with --reference: keep finished runs in DIR and reuse them")
    _add(g, "--set", choices=("calibration", "validation"), dest="statement_set",
                   help="with --reference: judge only the calibration or the validation statements")
    _add(g, "--k", type=float, default=2.0,
                   help="with --reference: coverage factor of the agreement rule (default 2)")
    _add(g, "--measurement", metavar="CAL.json|NAME=VALUE,…",
         help="with --reference and one model: the reference's ground-speed factors and instrument gains to judge "
              "with, from a calibration record (calibrate --reference … --json CAL.json) or as "
              "ground_speed.2.2=0.97,gain.pw_force=1.6 (default: set speeds, nominal gains)")
    _add(g, "--models", metavar="FILE",
         help="with --reference: a models file (baseline, calibrated, …) to judge side by side (default: the "
              "reference's packaged one, unless --parameter-set or --effect choose one model)")
    _add(g, "--model", action="append", default=[], metavar="LABEL", dest="model_labels",
         help="with --reference: judge only this model of the models file (repeatable)")


def run(args) -> int:
    from drillrig.reference.compare import compare_reference, side_by_side
    from drillrig.reference.measurement import MeasurementParameters
    from drillrig.reference.models import (
        chosen_models,
        compare_models,
        load_models,
        models_description,
        packaged_diagnosis,
        packaged_models,
    )
    from drillrig.reference.report import write_report
    from drillrig.reference.schema import load_reference
    from drillrig.simulation.effects import parse_effect_specs

    if args.run or args.sims or args.sim:
        raise DrillrigError("--reference compares the model with a reference file; give no run files and no --sim")
    seeds = 4 if args.seeds is None else args.seeds
    if seeds < 1:
        raise DrillrigError(f"--seeds must be at least 1 (got {seeds})")
    if args.max_duration is not None and args.max_duration < 5:
        raise DrillrigError(f"--max-duration must be at least 5 s (got {args.max_duration})")
    ref = load_reference(args.reference)
    if args.statement_set:
        ref = ref.subset(set=args.statement_set)
    effects = parse_effect_specs(args.effect)
    workers = getattr(args, "workers", None)
    kw = dict(seeds=seeds, first_seed=args.first_seed or 0, max_duration_s=args.max_duration, workers=workers,
              scheduler=args.scheduler, progress=True, cache_dir=args.cache, k=args.k)
    single = bool(args.parameter_set or effects)
    models_file = args.models or (None if single else packaged_models(ref.name))
    if single and (args.models or args.model_labels):
        raise DrillrigError("--parameter-set/--effect choose one model; --models/--model choose from a models file, "
                            "not both")
    measurement = MeasurementParameters.parse(ref, args.measurement) if args.measurement else None
    if measurement is not None and models_file is not None:
        raise DrillrigError("--measurement goes with one model (--parameter-set/--effect); a models file gives each "
                            "model's in its entry ('measurement:')")
    if models_file is None:
        if args.model_labels:
            raise DrillrigError(f"--model needs a models file; reference {ref.name!r} has none packaged "
                                f"(give --models FILE)")
        comparisons = {("model" if single else "baseline"): None}
    else:
        comparisons = {m.label: None for m in chosen_models(load_models(models_file), args.model_labels)}
    print(f"reference {ref.name!r}: {len(ref)} statements at {len(ref.conditions)} conditions, {seeds} seeds, "
          f"{len(comparisons)} model(s): {', '.join(comparisons)}")
    if models_file is None:
        label = next(iter(comparisons))
        comparisons[label] = compare_reference(ref, parameter_set=args.parameter_set,
                                               effects=[(e.name, e.params) for e in effects], label=label,
                                               measurement=measurement, **kw)
    else:
        comparisons = compare_models(ref, models_file, labels=args.model_labels or None, **kw)
    first = next(iter(comparisons.values()))
    print(first.table() if len(comparisons) == 1 else side_by_side(comparisons))
    if args.json:
        data = first.to_json() if len(comparisons) == 1 else \
            {"schema": "drillrig.reference_comparisons", "version": 1,
             "models": {lab: c.to_json() for lab, c in comparisons.items()}}
        from drillrig.runfile.safeio import write_json_output

        path = write_json_output(args.json, data)
        print(f"\nJSON: {path}")
    if args.report:
        from drillrig.diagnosis.report import reference_sections

        diagnosis = packaged_diagnosis(ref.name) if models_file is not None and not args.models else None
        description = models_description(models_file) if models_file is not None else ""
        sections = reference_sections(diagnosis) if diagnosis else ()
        print(f"report: {write_report(args.report, comparisons, sections, description)}")
    if len(comparisons) > 1:
        print(f"wall time {sum(c.wall_time_s for c in comparisons.values()):.0f} s")
    return 0
