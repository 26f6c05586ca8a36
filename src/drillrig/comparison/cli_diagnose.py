"""``drillrig diagnose RUN.h5 … [--effects a,b,…] [--seeds N] [--json FILE] [--report DIR]``.

Over runs at several speeds: tracks PSD peaks across speeds (spatial inputs vs resonances),
flags broadband excess growing with speed, fits each candidate effect's main parameter on
common terrain seeds, scores it on held-out runs and ranks the candidates by how much they
lower the model–measurement error, with a paired test against run-to-run variability.
Runs without ``/processed`` are processed first.
"""
from __future__ import annotations

import argparse

from drillrig.validate import arg_number


def run_diagnose(args) -> int:
    from drillrig.comparison.cli import parse_effect_spec
    from drillrig.comparison.diagnose import diagnose
    from drillrig.errors import DrillrigError

    if args.seeds < 1:
        raise DrillrigError(f"--seeds must be at least 1 (got {args.seeds})")
    candidates = [e for item in args.effects for e in item.split(",") if e] if args.effects else None
    from drillrig.simulation import get_effect

    for name in candidates or ():   # a misspelt effect is an error before any run is processed
        get_effect(name)
    model = [(s.name, s.params) for s in map(parse_effect_spec, args.with_effect)]
    d = diagnose(args.runs, candidates, model_effects=model, seeds=tuple(range(args.first_seed,
                                                                               args.first_seed + args.seeds)),
                 max_duration_s=args.max_duration, n_jobs=args.jobs, grid_points=args.grid)
    print(d.table())
    if args.json:
        print(f"\nJSON: {d.write_json(args.json)}")
    if args.report:
        print(f"report: {d.write_report(args.report)}")
    if d.best is not None:
        print(f"\nnext: drillrig compare {args.runs[0]} --sim --effect "
              f"{d.best.effect}:{d.best.main_parameter}={d.best.params[d.best.main_parameter]:.4g}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("diagnose", help="rank the effects the model lacks, from runs at several speeds",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", help="measured run files (processed or raw)")
    p.add_argument("--effects", action="append", default=[], metavar="A,B,…",
                   help="candidate effects (registered names or module:Class; default: every registered "
                        "effect that is not a baseline switch)")
    p.add_argument("--with", dest="with_effect", action="append", default=[], metavar="NAME[:param=value,…]",
                   help="an effect already in the model (kept on, not a candidate); repeatable")
    p.add_argument("--seeds", type=arg_number(lo=1, integer=True), default=2, help="terrain seeds per run in each ensemble (default 2)")
    p.add_argument("--first-seed", type=int, default=0, help="first terrain seed (default 0)")
    p.add_argument("--max-duration", type=arg_number(lo=1.0, units="s"), default=20.0,
                   help="cap on each simulation's steady duration, s (default 20)")
    p.add_argument("--grid", type=arg_number(lo=2, integer=True), default=5, help="grid points per candidate parameter (default 5)")
    p.add_argument("--jobs", type=arg_number(lo=1, integer=True), default=2, help="parallel simulations (default 2)")
    p.add_argument("--json", metavar="FILE", help="write the ranking, peaks and diagnosis as JSON")
    p.add_argument("--report", metavar="DIR", help="write before/after PSD figures and an HTML page")
    p.set_defaults(func=run_diagnose)
