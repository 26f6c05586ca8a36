"""How often pure noise makes an unexplained line: the residual's null, Gaussian against Fisher's z
(issue 28 §2, docs/validation.md "Outside inputs").

Four signals over four runs (1.1–4.4 m/s) of white noise, each measured run a Welch estimate of
``--measured-s`` seconds and each model run a Welch estimate of ``--model-s`` seconds of the same
process (one model seed), so no line is there to find.  Each data set is described twice: with
only the residual's sd (a Gaussian null) and with both sides' dof (Fisher's z, as diagnose does).
Prints the share of data sets with a line, single-run and weak (on the runs together).

    PYTHONPATH=src .venv/bin/python benchmarks/bench_line_false_alarms.py [--trials 200] [--seed 1]
        [--measured-s 16] [--model-s 12]
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy import signal

from drillrig.comparison import metrics
from drillrig.comparison.residual import describe_residual
from drillrig.processing.spectra import n_welch_segments
from drillrig.simulation.parameters import machine_lengths_m

FS_HZ = 100.0
SPEEDS_MPS = (1.1, 2.2, 3.3, 4.4)
NPERSEG = 400                   # 4-s segments, 0.25 Hz, as diagnose's runs
BAND_BINS = 61                  # 0–15 Hz


def welch_db(rng, n_samples: int) -> np.ndarray:
    _, p = signal.welch(rng.standard_normal(n_samples), fs=FS_HZ, nperseg=NPERSEG, noverlap=NPERSEG // 2)
    return metrics.to_db(p)[:BAND_BINS]


def dof(n_samples: int) -> float:
    return float(metrics.welch_dof(n_welch_segments(n_samples, FS_HZ), FS_HZ))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--measured-s", type=float, default=16.0)
    ap.add_argument("--model-s", type=float, default=12.0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    n_meas, n_model = int(args.measured_s * FS_HZ), int(args.model_s * FS_HZ)
    nu, mu = dof(n_meas), dof(n_model)
    sd = float(np.hypot(metrics.db_std(nu), metrics.db_std(mu)))
    lengths = machine_lengths_m()
    f = np.fft.rfftfreq(NPERSEG, 1 / FS_HZ)[:BAND_BINS]
    counts = {how: {"any": 0, "single": 0, "weak": 0} for how in ("gaussian", "fisher_z")}
    for _ in range(args.trials):
        meas, model = {}, {}
        for k in range(4):
            meas[f"s{k}"] = np.array([welch_db(rng, n_meas) for _ in SPEEDS_MPS])
            model[f"s{k}"] = np.array([welch_db(rng, n_model) for _ in SPEEDS_MPS])
        for how, sigma, dofs in (("gaussian", sd, None), ("fisher_z", None, (nu, mu))):
            lines = [u for u in describe_residual(f, meas, model, sigma, SPEEDS_MPS, lengths, dof=dofs)
                     if u.kind != "broadband"]
            c = counts[how]
            c["any"] += bool(lines)
            c["single"] += any(not u.stacked for u in lines)
            c["weak"] += any(u.stacked for u in lines)
    print(f"{args.trials} data sets of pure noise: {args.measured_s:g}-s runs (ν {nu:.1f}) against one "
          f"{args.model_s:g}-s model run (μ {mu:.1f}), residual sd {sd:.2f} dB")
    for how, c in counts.items():
        print(f"  {how:9s} null: a line in {c['any']} ({100 * c['any'] / args.trials:.1f} %), "
              f"single-run {c['single']}, weak {c['weak']}")


if __name__ == "__main__":
    main()
