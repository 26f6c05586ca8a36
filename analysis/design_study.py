"""How fast can each design of thesis §5.4 seed at a given depth consistency?

Runs the ``sim/studies/design_speed.yaml`` sweep (resumable: rerunning reuses finished runs),
plots opener-depth standard deviation and row-unit acceleration variance against speed for
each design (mean over replicates with a 95 % t-interval), and prints, per design, the highest
speed at which the mean depth SD stays at or below the target.  The default target is the
baseline's depth SD at 2.2 m/s, the speed the thesis' drill was typically run at: "how fast can
this design go and still place seed as consistently as today's drill does at 2.2 m/s".

    python analysis/design_study.py [--target-sd-mm 6.5] [--workers 2] [--out sweeps/design_speed]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import stats  # noqa: E402

from drillrig.studies.study import Study, run_study  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REFERENCE_SPEED_MPS = 2.2


def by_speed(table: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per design and speed: mean of ``column`` over replicates, its 95 % t-interval half-width, n."""
    ok = table[table["status"] == "ok"]
    g = ok.groupby(["design", "speed_mps"])[column]
    out = g.agg(mean="mean", sd="std", n="count").reset_index()
    out["half_width"] = stats.t.ppf(0.975, np.maximum(out["n"] - 1, 1)) * out["sd"] / np.sqrt(out["n"])
    return out


def max_speed_meeting(speeds, values, target: float) -> float:
    """Highest speed up to which ``values`` (ordered by speed) stay <= target, by linear
    interpolation at the first crossing; NaN if even the lowest speed misses, the top speed if
    none is missed."""
    speeds, values = np.asarray(speeds, float), np.asarray(values, float)
    if values[0] > target:
        return float("nan")
    above = np.nonzero(values > target)[0]
    if above.size == 0:
        return float(speeds[-1])
    i = above[0]
    return float(np.interp(target, values[i - 1:i + 1], speeds[i - 1:i + 1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--study", default="sim/studies/design_speed.yaml",
                    help="a study file or a packaged name (default sim/studies/design_speed.yaml)")
    ap.add_argument("--out", default=str(ROOT / "sweeps" / "design_speed"))
    ap.add_argument("--workers", type=int, default=None, help="local Dask workers (0 = serial)")
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--target-sd-mm", type=float, default=None,
                    help=f"opener depth SD target (default: the baseline's at {REFERENCE_SPEED_MPS} m/s)")
    args = ap.parse_args(argv)

    study = Study.load(args.study)
    res = run_study(study, args.out, workers=args.workers, scheduler=args.scheduler)
    table = res.table
    depth = by_speed(table, "opener_depth_sd_mm")
    accel = by_speed(table, "ru_accel_var")
    target = args.target_sd_mm
    if target is None:
        ref = depth[(depth["design"] == "baseline") & np.isclose(depth["speed_mps"], REFERENCE_SPEED_MPS)]
        target = float(ref["mean"].iloc[0])
        how = f"the baseline's at {REFERENCE_SPEED_MPS} m/s"
    else:
        how = "given"

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, data, label in ((axes[0], depth, "Opener depth SD (mm)"),
                            (axes[1], accel, "Row-unit accel z variance ((m/s²)²)")):
        for design in study.designs:
            d = data[data["design"] == design]
            ax.errorbar(d["speed_mps"], d["mean"], yerr=d["half_width"], marker="o", capsize=3, label=design)
        ax.set_xlabel("Speed (m/s)")
        ax.set_ylabel(label)
        ax.set_yscale("log")   # a limit cycle in one replicate is 1000x the rest; keep both readable
        ax.grid(True, alpha=0.3)
    axes[0].axhline(target, color="k", ls="--", lw=1, label=f"target {target:.2f} mm ({how})")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Depth consistency (front row unit)")
    axes[1].set_title("Row-unit vibration")
    fig.suptitle(f"Design study: mean of {study.replicates} replicates, 95 % t-intervals, "
                 f"{study.conditions['pressure_kpa'][0]:g} kPa, {study.conditions['depth_mm'][0]:g} mm setting")
    fig.tight_layout()
    png = Path(args.out) / "design_study.png"
    fig.savefig(png, dpi=110)

    failed = table[table["status"] != "ok"]
    print(f"{len(table)} runs ({len(failed)} failed), results in {res.out_dir}; figure {png}")
    print(f"opener depth SD target: {target:.2f} mm ({how})")
    print(f"{'design':<20}{'max speed (m/s)':>16}{'depth SD at 2.2':>17}{'at 4.4 m/s':>12}{'accel var 2.2':>15}"
          f"{'at 4.4':>9}")
    for design in study.designs:
        d = depth[depth["design"] == design].sort_values("speed_mps")
        a = accel[accel["design"] == design].set_index("speed_mps")["mean"]
        vmax = max_speed_meeting(d["speed_mps"], d["mean"], target)
        top = d["speed_mps"].max()
        text = ("none studied" if np.isnan(vmax) else f">= {vmax:.2f}" if vmax == top else f"{vmax:.2f}")
        sd = d.set_index("speed_mps")["mean"]
        print(f"{design:<20}{text:>16}{sd.get(2.2, np.nan):>17.2f}{sd.get(4.4, np.nan):>12.2f}"
              f"{a.get(2.2, np.nan):>15.3f}{a.get(4.4, np.nan):>9.3f}")
    for _, row in failed.iterrows():
        print(f"  failed {row['run_id']}: {str(row['error']).splitlines()[0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
