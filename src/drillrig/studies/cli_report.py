"""``drillrig report RUN.h5 …``: the CLI face of :func:`drillrig.studies.report.write_report`."""
from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("report", help="thesis-style figures (Figs. 4.5-4.12) for a set of runs",
                       description="PNG figures and one HTML page for run files, measured or simulated: "
                                   "variance with CI, PSD grid, peak contribution, packer force, coherence. "
                                   "A raw run is processed in memory, its file left as it was.")
    p.add_argument("runs", nargs="+", metavar="RUN.h5")
    p.add_argument("--out", metavar="DIR", default="report", help="output directory (default: report)")
    p.add_argument("--title", default="drillrig report")
    p.add_argument("--no-single-inputs", action="store_true",
                   help="leave out Fig. 4.11 (it simulates four single-input runs, ~20 s each)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=report)


def report(args) -> int:
    from drillrig.studies.report import write_report

    page = write_report(args.runs, args.out, title=args.title, single_inputs=not args.no_single_inputs,
                        progress=not args.no_progress)
    print(f"report: {page}")
    return 0
