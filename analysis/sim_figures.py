"""Thesis-style figures from simulations: row-unit, boom and subframe vertical-acceleration PSDs
at 1.1, 2.2 and 3.3 m/s with and without furrows (like Figs. 3.9-3.11), and the single-input
study at 2.2 m/s (like Fig. 4.11).

    .venv/bin/python analysis/sim_figures.py --out figures/ [--duration 60] [--seed 1]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy.signal import welch

from drillrig.simulation import Conditions, simulate

SIGNALS = {"ru_accel_z": "Row unit", "boom_accel_z": "Boom", "sf_accel_z": "Subframe-rear"}


def _psd_db(x):
    f, p = welch(x - x.mean(), fs=100.0, nperseg=400, noverlap=200, window="hann")
    return f, 10 * np.log10(p)


def speed_figures(out: Path, duration: float, seed: int) -> None:
    speeds = (1.1, 2.2, 3.3)
    runs = {(v, fur): simulate(Conditions(v, 5500, 25, duration, seed), switches={"furrow_input": fur}).processed()
            for v in speeds for fur in (True, False)}
    for sig, title in SIGNALS.items():
        fig, axes = plt.subplots(len(speeds), 1, figsize=(6, 8), sharex=True)
        for ax, v in zip(axes, speeds):
            for fur, style in ((True, "r-"), (False, "b--")):
                f, db = _psd_db(runs[(v, fur)][sig])
                ax.plot(f, db, style, label="Simulated" + ("" if fur else " - no furrow"))
            for fp in (v / 0.66, v / 0.359):
                ax.axvline(fp, color="k", ls=":", lw=0.8)
            ax.set_xlim(0, 10)
            ax.set_ylabel("Spectral density (dB/Hz)")
            ax.set_title(f"{title} vertical acceleration PSD - {v} m/s")
        axes[0].legend()
        axes[-1].set_xlabel("Frequency (Hz)")
        fig.tight_layout()
        fig.savefig(out / f"psd_{sig}.png", dpi=120)
        plt.close(fig)


def single_input_figure(out: Path, duration: float, seed: int) -> None:
    cases = {"Input at all wheels": {},
             "Row unit input only": {"terrain_walking_axle": False, "terrain_tail_wheel": False},
             "Tail wheel input only": {"terrain_walking_axle": False, "terrain_row_units": False},
             "Walking axle wheel input only": {"terrain_tail_wheel": False, "terrain_row_units": False}}
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, sw in cases.items():
        x = simulate(Conditions(2.2, 5500, 25, duration, seed), switches=sw).processed()["ru_accel_z"]
        f, db = _psd_db(x)
        ax.plot(f, db, label=f"{label} (var {np.var(x):.3g})")
    ax.set_xlim(0, 10)
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Spectral density (dB/Hz)")
    ax.set_title("Row unit vertical accel PSD - 2.2 m/s - single input locations")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "single_inputs_ru_accel_z.png", dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("figures"))
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    speed_figures(a.out, a.duration, a.seed)
    single_input_figure(a.out, a.duration, a.seed)
    print(f"figures written to {a.out}/")


if __name__ == "__main__":
    main()
