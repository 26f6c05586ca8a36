"""Is the fitted strength's stated uncertainty honest?  A Monte-Carlo coverage check of diagnose's
``selected_effects[].uncertainty`` (issue 9).

For each effect, ``--datasets`` model-made datasets (four field-like runs at 1.1–4.4 m/s, 32 s
steady, :func:`drillrig.datasets.hidden.write_hidden_dataset`, seeds 7000 and up) carry it at a known
strength on the default baseline.  Each is diagnosed with that effect as the only candidate and the
baseline as given (``calibration=False``: the baseline is right here, so only the strength's own
uncertainty is measured), at small settings (2 model seeds, 12-s model runs, 19 null replicates).
For every dataset where the effect is selected, z = (fitted − hidden) / stated uncertainty, for
the fit with the uncertainty diagnose gives it (the larger of the calibration's and the re-simulated
spread) and with the calibration's alone, and for the strength diagnose states: the fit corrected
for its bias (û² / median of the refits) when the re-simulation finds one.  An honest 1σ covers the
truth in 68 % of the datasets and 2σ in 95 %.  And the share of datasets whose stated interval
(``selected_effects[].interval``: the fit inverted over data sets the model makes at the strengths
near it, reduced as the runs were, at the level it states, 90 % with 19 replicates) holds the hidden
strength, per effect and over all.

Resumable: each dataset's result is cached in ``CACHE/<name>.json``.

    .venv/bin/python benchmarks/bench_strength_coverage.py [--cache DIR] [--datasets 8] [--workers 2]
        [--effects residue_clumps stone_impacts coulomb_friction]
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

# the benchmark's middle strengths (bench_diagnose_power.py: where the visibility reaches 2 dB)
HIDDEN = {"residue_clumps": ("clumps_per_m", 0.709), "stone_impacts": ("stones_per_m", 0.991),
          "coulomb_friction": ("link_coulomb_nm", 27.8)}


def one(effect: str, i: int, cache: Path, workers: int, max_duration_s: float) -> dict:
    from drillrig.datasets.hidden import HiddenDataset, write_hidden_dataset
    from drillrig.diagnosis.runs import diagnose

    out = cache / f"{effect}_{i}_{max_duration_s:g}s_interval.json"
    if out.exists():
        return json.loads(out.read_text())
    name, value = HIDDEN[effect]
    spec = HiddenDataset(f"{effect}_{i}", effect, {name: value}, first_seed=7000 + 4 * i)
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        runs = write_hidden_dataset(d, spec, workers=workers)
        dg = diagnose(runs, [effect], calibration=False, seeds=(0, 1), max_duration_s=max_duration_s, bootstrap=19,
                      power_replicates=0, workers=workers, progress=False)
    sel = dg.selected_effects
    row = {"effect": effect, "dataset": i, "hidden": value, "selected": bool(sel), "wall_s": time.perf_counter() - t}
    if sel:
        c = dg.selected[0]
        spread = c.strength_spread or {}
        fitted = float(sel[0]["params"][name])
        row.update(fitted=fitted, stated=sel[0]["uncertainty"], calibration=sel[0]["uncertainty_calibration"],
                   resimulated=sel[0]["uncertainty_resimulated"], refit_median=spread.get("median"),
                   simulated_at=spread.get("simulated_at"), interval=sel[0].get("interval"))
    out.write_text(json.dumps(row) + "\n")
    return row


def headline(r: dict) -> tuple[float, float]:
    """The strength diagnose states and its sd: the fit corrected for its bias when the re-simulation
    finds one (:func:`drillrig.diagnosis.runs.bias_corrected`), else the fit ± its uncertainty."""
    from drillrig.diagnosis.runs import bias_corrected

    bc = bias_corrected({"sd": r["resimulated"], "median": r["refit_median"], "replicates": 19,
                         "simulated_at": r["simulated_at"]}) if r.get("refit_median") else None
    return (bc["value"], bc["uncertainty"]) if bc else (r["fitted"], r["stated"])


def summary(rows: list[dict]) -> None:
    for effect in dict.fromkeys(r["effect"] for r in rows):
        rs = [r for r in rows if r["effect"] == effect]
        sel = [r for r in rs if r["selected"]]
        print(f"{effect} at {rs[0]['hidden']:g}: selected in {len(sel)} of {len(rs)} datasets")
        if not sel:
            continue
        fit = np.array([r["fitted"] for r in sel])
        hidden = rs[0]["hidden"]
        print(f"  fitted: mean {fit.mean():.3g}, sd over datasets {fit.std(ddof=1) if fit.size > 1 else np.nan:.3g} "
              f"(hidden {hidden:g}; mean ratio {np.mean(fit / hidden):.2f})")
        for label, key in (("stated", "stated"), ("calibration only", "calibration")):
            sd = np.array([r[key] if r[key] is not None else np.nan for r in sel], dtype=float)
            z = (fit - hidden) / sd
            print(f"  {label:17s} median sd {np.nanmedian(sd):.3g}: |z| < 1 in {np.mean(np.abs(z) < 1):.0%} "
                  f"(nominal 68 %), |z| < 2 in {np.mean(np.abs(z) < 2):.0%} (nominal 95 %); "
                  f"z = {', '.join(f'{v:+.1f}' for v in z)}")
        # the bootstrap's bias correction, û² / median of the refits at û (diagnose's sentence)
        said, said_sd = np.array([headline(r) for r in sel]).T
        err_said, err_fit = (np.mean(np.abs(x - hidden)) / hidden for x in (said, fit))
        z = (said - hidden) / said_sd
        print(f"  the strength stated (bias-corrected in {sum(v != f for v, f in zip(said, fit))}): mean ratio "
              f"{np.mean(said / hidden):.2f}, mean |error| {err_said:.0%} against {err_fit:.0%} for the fit; "
              f"with its sd (median {np.median(said_sd):.3g}) |z| < 1 in {np.mean(np.abs(z) < 1):.0%}, |z| < 2 in "
              f"{np.mean(np.abs(z) < 2):.0%}; z = {', '.join(f'{v:+.1f}' for v in z)}")
        # the interval (effect_test.strength_interval): the fit inverted on the emulator, its bias inside
        ivs = [r["interval"] for r in sel if r.get("interval")]
        if ivs:
            hit = [iv["low"] <= hidden <= iv["high"] for iv in ivs]
            width = np.median([iv["high"] - iv["low"] for iv in ivs])
            print(f"  the {100 * min(iv['level'] for iv in ivs):.0f} % interval covers the hidden strength in "
                  f"{sum(hit)} of {len(ivs)} ({np.mean(hit):.0%}); median width {width:.3g}; "
                  + ", ".join(f"{iv['low']:.3g}..{iv['high']:.3g}" for iv in ivs))
    ivs = [(r["interval"], r["hidden"]) for r in rows if r["selected"] and r.get("interval")]
    if ivs:
        hit = [iv["low"] <= hidden <= iv["high"] for iv, hidden in ivs]
        print(f"every effect: the {100 * min(iv['level'] for iv, _ in ivs):.0f} % interval covers the hidden "
              f"strength in {sum(hit)} of {len(hit)} ({np.mean(hit):.0%})")
    walls = [r["wall_s"] for r in rows]
    print(f"median {np.median(walls) / 60:.1f} min per dataset")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "drillrig_strength_coverage"))
    ap.add_argument("--datasets", type=int, default=8, help="datasets per effect")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-duration", type=float, default=20.0, help="model runs' length (s; diagnose's default)")
    ap.add_argument("--effects", nargs="+", default=list(HIDDEN), choices=list(HIDDEN))
    args = ap.parse_args()
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    rows = []
    for i in range(args.datasets):          # effects interleaved, so a stopped run has some of each
        for effect in args.effects:
            rows.append(one(effect, i, cache, args.workers, args.max_duration))
            r = rows[-1]
            print(f"  {effect} #{i}: " + (f"fitted {r['fitted']:.3g} ± {r['stated']:.2g} (calibration "
                                          f"± {r['calibration']:.2g})" if r["selected"] else "not selected")
                  + f", {r['wall_s']:.0f} s", flush=True)
    summary(rows)


if __name__ == "__main__":
    main()
