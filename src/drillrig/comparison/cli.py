"""``drillrig compare RUN.h5 SIM.h5 [SIM2.h5 …]``, ``drillrig compare RUN.h5 --sim [--effect …]`` or
``drillrig compare --reference thesis`` (the model against the thesis' field results, see
:mod:`drillrig.reference.cli`).

Prints the comparison table and writes, on request, ``--json FILE``, PNGs (``--plot DIR``)
and an HTML report (``--report DIR``).  With ``--sim`` the simulator runs RUN's conditions
over ``--seeds`` terrain seeds, with each ``--effect NAME[:param=value,…]`` switched on.
"""
from __future__ import annotations

import argparse
import logging
import tempfile
from pathlib import Path

from drillrig.errors import DrillrigError
from drillrig.runfile import Run, open_run
from drillrig.simulation.effects import EffectSpec, parse_effect_spec  # noqa: F401 (re-exported)

log = logging.getLogger(__name__)


def conditions_from_run(run: Run) -> dict:
    """The operating conditions a simulation of ``run`` must reproduce.

    ``speed_mps``, ``hydraulic_pressure_kpa``, ``depth_mm`` from ``/meta``; the steady
    window ``(t_start, t_end)`` (s) and its duration from ``/processed`` attrs.
    """
    missing = [k for k in ("speed_mps", "hydraulic_pressure_kpa", "depth_mm") if k not in run.meta]
    if missing:
        raise DrillrigError(f"{run.path}: /meta lacks {missing}, needed to simulate its conditions")
    p = run.processed
    if p is None:
        raise DrillrigError(f"{run.path}: no /processed group, so no steady window to simulate; "
                            f"run `drillrig process {run.path}` first")
    return {"run_id": run.run_id, "speed_mps": float(run.meta["speed_mps"]),
            "hydraulic_pressure_kpa": float(run.meta["hydraulic_pressure_kpa"]),
            "depth_mm": float(run.meta["depth_mm"]), "steady_window_s": (p.t_start, p.t_end),
            "duration_s": p.t_end - p.t_start}


def simulate_conditions(run: Run, effects: list[EffectSpec], seeds: list[int], out_dir: Path,
                        n_jobs: int | None = None) -> list[Path]:
    """Simulate ``run``'s conditions once per terrain seed with ``effects`` on; returns the run files.

    Each simulation lasts as long as the measured steady window, so both sides have about
    the same number of Welch segments; the files are processed by the same code as the
    measurement (the simulator's ``write`` runs the analysis).
    """
    from drillrig.simulation import Conditions, simulate_many

    c = conditions_from_run(run)
    out_dir.mkdir(parents=True, exist_ok=True)
    conds = [Conditions(c["speed_mps"], c["hydraulic_pressure_kpa"], c["depth_mm"], c["duration_s"], seed,
                        run_id=f"{c['run_id']}_sim_s{seed}") for seed in seeds]
    log.info("simulating %s over seeds %s with effects %s into %s", c, seeds, effects, out_dir)
    return [Path(p) for p in simulate_many(conds, out_dir=out_dir, n_jobs=n_jobs,
                                           effects=[(e.name, e.params) for e in effects])]


def run_compare(args) -> int:
    from drillrig.comparison.compare import compare

    if args.reference:
        from drillrig.reference.cli import run as run_reference

        return run_reference(args)
    if not args.run:
        raise DrillrigError("give a measured run file (drillrig compare RUN.h5 …) or --reference NAME|FILE")
    if args.seeds is None:
        args.seeds = 5
    if args.sim == bool(args.sims):
        raise DrillrigError("give either simulated run files (drillrig compare RUN.h5 SIM.h5 …) or --sim, not "
                            + ("both" if args.sim else "neither"))
    if args.effect and not args.sim:
        raise DrillrigError("--effect only applies with --sim")
    if args.sim and args.seeds < 1:
        raise DrillrigError(f"--seeds must be at least 1 (got {args.seeds})")
    run = open_run(args.run)
    effects = [parse_effect_spec(e) for e in args.effect]
    if args.sim:
        out = Path(args.sim_dir) if args.sim_dir else Path(tempfile.mkdtemp(prefix=f"drillrig_sim_{run.run_id}_"))
        sims = simulate_conditions(run, effects, list(range(args.first_seed, args.first_seed + args.seeds)), out,
                                   args.jobs)
        print(f"simulated {len(sims)} seed(s) into {out}")
    else:
        sims = args.sims
    signals = [s for item in args.signals for s in item.split(",") if s] if args.signals else None
    c = compare(run, sims, signals=signals, bands=args.band_width, band_of_interest=tuple(args.band),
                threshold_db=args.threshold_db)
    print(c.table())
    if args.json:
        print(f"\nJSON: {c.write_json(args.json)}")
    if args.plot:
        paths = c.write_figures(args.plot)
        print(f"figures: {len(paths)} PNG in {args.plot}")
    if args.report:
        print(f"report: {c.write_report(args.report)}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("compare", help="compare a measured run with simulations of it",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", nargs="?", help="measured run file (processed)")
    p.add_argument("sims", nargs="*", help="simulated run files (processed), the model ensemble")
    p.add_argument("--sim", action="store_true", help="simulate RUN's conditions as the model ensemble")
    p.add_argument("--effect", action="append", default=[], metavar="NAME[:param=value,…]",
                   help="with --sim: switch on an effect (repeatable); NAME may be module:Class")
    p.add_argument("--seeds", type=int, help="with --sim: terrain seeds in the ensemble (default 5; "
                                              "with --reference 4)")
    p.add_argument("--first-seed", type=int, default=0, help="with --sim: first terrain seed (default 0)")
    p.add_argument("--jobs", type=int, help="with --sim: parallel simulations (default: all cores)")
    p.add_argument("--sim-dir", help="with --sim: where the simulated runs go (default: a new temp directory)")
    p.add_argument("--signals", nargs="+", help="signals to compare (default: all in both)")
    p.add_argument("--band", nargs=2, type=float, default=(0.5, 15.0), metavar=("LO_HZ", "HI_HZ"),
                   help="band of interest (default 0.5 15)")
    p.add_argument("--band-width", type=float, default=1.0, help="width of the error bands, Hz (default 1)")
    p.add_argument("--threshold-db", type=float, default=3.0, help="smallest band error reported in words (dB)")
    p.add_argument("--json", metavar="FILE", help="write the metrics and findings as JSON")
    p.add_argument("--plot", metavar="DIR", help="write PNG figures")
    p.add_argument("--report", metavar="DIR", help="write an HTML report (index.html + PNGs)")
    from drillrig.reference.cli import add_arguments

    add_arguments(p)
    p.set_defaults(func=run_compare)
