"""Accuracy of the evidence diagnose reports beside its ranking, over many terrain seeds:

* the ground-speed factor (:func:`drillrig.comparison.ground_speed.estimate_ground_speed_factor`)
  on runs made 8 % slower than their metadata and on runs at their set speed — bias, scatter, the
  stated uncertainty and how often ±2σ covers the truth;
* what is unexplained (:func:`drillrig.comparison.residual.describe_residual`) on runs with a 1.5 m,
  3 mm field undulation and with a 600 N boom vibration at 9.5 Hz (inputs outside the effect
  library): how often the line is found with the right kind, its wavelength (frequency) error and
  coverage, and the input size estimated through the model's response
  (:func:`~drillrig.comparison.residual.estimate_input_size`) against the truth; and on controls,
  how often a line is reported where there is none.

Each seed's "measured" runs are simulated in memory at 1.1–4.4 m/s (24 s steady); the model is the
baseline at the set speeds over two other seeds.

    .venv/bin/python benchmarks/bench_evidence.py [--seeds 8] [--workers 2]
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

SPEEDS = (1.1, 2.2, 3.3, 4.4)
SIGNALS = ("ru_accel_z", "pw_force", "sf_accel_z", "boom_accel_z")
UNDULATION = ("power_plugins:FieldUndulation", {"wavelength_m": 1.5, "amplitude_m": 0.003})
BOOM = ("power_plugins:BoomVibration", {"frequency_hz": 9.5, "force_n": 600.0})


def spectra_of(results):
    from drillrig.processing import spectra
    from drillrig.processing.results import Spectrum

    out = []
    for r in results:
        proc = r.processed()
        psd = {}
        for s in SIGNALS:
            f, psd[s] = spectra.welch_psd(proc[s], 100.0)
        out.append(Spectrum(f, psd, {}, 0.25, 0.5, "hann", spectra.n_welch_segments(proc[SIGNALS[0]].size, 100.0)))
    return out


def main() -> None:
    from drillrig.comparison import metrics
    from drillrig.comparison.ground_speed import estimate_ground_speed_factor
    from drillrig.comparison.residual import describe_residual, estimate_input_size
    from drillrig.simulation import Conditions, simulate_many
    from drillrig.simulation.parameters import machine_lengths_m

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    lengths = machine_lengths_m()
    t0 = time.perf_counter()
    print(f"load {os.getloadavg()[0]:.1f}, {a.seeds} seeds", flush=True)
    gs = {0.92: [], 1.0: []}
    found = {"undulation": [], "boom": []}
    sizes = {"undulation": [], "boom": []}
    false_lines = 0
    for j in range(a.seeds):
        model = spectra_of(simulate_many([Conditions(v, 5500, 25, 24.0, 2 * j + q) for v in SPEEDS for q in (0, 1)],
                                         workers=a.workers))
        levels = {s: np.array([np.median([metrics.to_db(model[2 * i + q].psd[s]) for q in (0, 1)], axis=0)
                               for i in range(4)]) for s in SIGNALS}
        dof = metrics.welch_dof(model[0].n_segments, 100.0)
        sig_model = float(metrics.db_std(dof)) / np.sqrt(2)
        f = model[0].frequency_hz
        for k in gs:
            meas = spectra_of(simulate_many([Conditions(k * v, 5500, 25, 24.0, 1000 + j) for v in SPEEDS],
                                            workers=a.workers))
            g = estimate_ground_speed_factor(SPEEDS, meas, lengths, model_spectra=levels, model_sigma_db=sig_model)
            gs[k].append((g.value, g.uncertainty))
        for name, effect in (("undulation", UNDULATION), ("boom", BOOM), ("control", None)):
            meas = spectra_of(simulate_many([Conditions(v, 5500, 25, 24.0, 2000 + 10 * j) for v in SPEEDS],
                                            workers=a.workers, effects=[effect] if effect else []))
            mdb = {s: np.array([metrics.to_db(m.psd[s]) for m in meas]) for s in SIGNALS}
            items = [u for u in describe_residual(f, mdb, levels, np.hypot(sig_model * np.sqrt(2), sig_model),
                                                  SPEEDS, lengths) if u.kind != "broadband"]
            if name == "control":
                false_lines += bool(items)
                continue
            kind = "speed_proportional" if name == "undulation" else "fixed_frequency"
            want = 1.5 if name == "undulation" else 9.5
            hit = next((u for u in items if u.kind == kind and abs(
                (u.wavelength_m if name == "undulation" else u.frequency_hz) / want - 1) < 0.05), None)
            if hit is None:
                found[name].append(None)
                continue
            value = hit.wavelength_m if name == "undulation" else hit.frequency_hz
            unc = hit.wavelength_uncertainty_m if name == "undulation" else hit.frequency_uncertainty_hz
            found[name].append((value, unc))
            est = estimate_input_size(hit, [Conditions(v, 5500, 25, 24.0) for v in SPEEDS], f, mdb, seeds=(0,),
                                      workers=a.workers)
            truth = 3.0 if name == "undulation" else 600.0
            sizes[name].append((est["value"] / truth, est["uncertainty_factor"]))
        print(f"  seed {j}: done ({time.perf_counter() - t0:.0f} s)", flush=True)

    print("\nground-speed factor (true / set speed), 4 speeds, model at the set speeds over 2 seeds")
    print(f"  {'true':>6} {'mean':>8} {'sd':>7} {'mean σ':>8} {'|z|<2':>7}")
    for k, rows in gs.items():
        v, u = np.array(rows).T
        z = (v - k) / u
        print(f"  {k:6.2f} {v.mean():8.4f} {v.std(ddof=1):7.4f} {u.mean():8.4f} {np.mean(np.abs(z) < 2):7.0%}")
    print("\nunexplained lines (inputs outside the library)")
    for name, want, unit in (("undulation", 1.5, "m"), ("boom", 9.5, "Hz")):
        rows = [x for x in found[name] if x is not None]
        line = f"  {name:<11} found as {'a line moving with speed' if name == 'undulation' else 'a fixed line'} " \
               f"within 5 %: {len(rows)}/{len(found[name])}"
        if rows:
            v, u = np.array(rows).T
            line += (f"; {'wavelength' if name == 'undulation' else 'frequency'} {v.mean():.3f} ± {v.std(ddof=1):.3f} "
                     f"{unit} (truth {want}), mean stated σ {u.mean():.3f}, |z|<2 in "
                     f"{np.mean(np.abs((v - want) / u) < 2):.0%}")
        print(line)
        if sizes[name]:
            r, fac = np.array(sizes[name]).T
            print(f"  {'':<11} size estimate / truth: median {np.median(r):.2f}, range {r.min():.2f}–{r.max():.2f}; "
                  f"stated factor median {np.median(fac):.2f}; within the stated factor: "
                  f"{np.mean((r <= fac) & (r >= 1 / fac)):.0%}")
    print(f"  controls with a line reported: {false_lines}/{a.seeds}")
    print(f"\n{time.perf_counter() - t0:.0f} s, load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
