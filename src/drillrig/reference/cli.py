"""``drillrig compare --reference thesis|FILE.yaml``: the model against a measured reference.

Runs the model at every condition the reference needs (the thesis: the 16-condition field
matrix) over ``--seeds`` terrain seeds, as long as the measured runs (``--max-duration``
caps it), on local worker processes or a Dask cluster (``--scheduler``), and prints the
statement-by-statement table; ``--json FILE`` and ``--report DIR`` (HTML with figures) write it.
``--params FILE`` and ``--effect`` choose the model (default: the packaged parameter set).
"""
from __future__ import annotations

import argparse
import logging

from drillrig.errors import DrillrigError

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
    _add(g, "--params", metavar="FILE", help="with --reference: the model's parameter set (default: packaged)")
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


def run(args) -> int:
    from drillrig.reference.compare import compare_reference
    from drillrig.reference.schema import load_reference
    from drillrig.simulation.effects import parse_effect_spec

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
    effects = [parse_effect_spec(e) for e in args.effect]
    workers = args.workers if getattr(args, "workers", None) is not None else getattr(args, "jobs", None)
    print(f"reference {ref.name!r}: {len(ref)} statements at {len(ref.conditions)} conditions, {seeds} seeds")
    cmp = compare_reference(ref, parameter_set=args.params, effects=[(e.name, e.params) for e in effects],
                            seeds=seeds, first_seed=args.first_seed, max_duration_s=args.max_duration,
                            workers=workers, scheduler=args.scheduler, progress=True, cache_dir=args.cache,
                            k=args.k, label="baseline" if not (args.params or effects) else "model")
    print(cmp.table())
    if args.json:
        print(f"\nJSON: {cmp.write_json(args.json)}")
    if args.report:
        print(f"report: {cmp.write_report(args.report)}")
    return 0
