"""``drillrig demo``: the main job on the embedded default, end to end, ending with where the output is.

Today: a copy of the bundled sample run is processed and its figures written.  Each stage
that lands (acquisition through the simulated cDAQ, simulation, compare, diagnose,
report) joins the story here.
"""
from __future__ import annotations

import shutil
from pathlib import Path

SAMPLE_RUN = "synthetic_2p2mps.h5"


def find_sample_data() -> Path:
    """The repository's ``sample_data/`` (the demo runs from a source checkout)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "sample_data").is_dir() and (parent / "pyproject.toml").exists():
            return parent / "sample_data"
    from drillrig.errors import DrillrigError

    raise DrillrigError("sample_data/ not found: run the demo from a drillrig source checkout (make demo)")


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the whole story on the bundled sample data")
    p.add_argument("--out", default="demo_output", metavar="DIR", help="output directory (default demo_output)")
    p.set_defaults(func=run)


def run(args) -> int:
    from drillrig.processing import process_run
    from drillrig.processing.cli import print_summary
    from drillrig.processing.plots import write_run_figures

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    src = find_sample_data() / SAMPLE_RUN
    run_path = out / SAMPLE_RUN
    shutil.copyfile(src, run_path)  # processing writes into the run; the bundled sample stays pristine
    print(f"[1/2] processing {run_path} (copy of {src})")
    result = process_run(run_path)
    print_summary(result)
    print("[2/2] figures")
    figures = write_run_figures(result, out / "figures")
    for f in figures:
        print(f"  {f}")
    print(f"\nDone. Processed run: {run_path}\nFigures: {out / 'figures'}")
    return 0
