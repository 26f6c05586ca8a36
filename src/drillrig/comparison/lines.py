"""Lines the calibration must not swallow (issue 28 §2).

A calibration fits the baseline's uncertain masses and stiffnesses to every bin of the runs; an
input outside the library at a fixed frequency near a resonance (a force on the boom at 2.6 Hz,
beside its 3.08 Hz mode) pulls the resonance towards it, and what the calibrated model leaves is a
shoulder the residual calls broadband excess — no frequency, no force.  So the residual is read
against the baseline *before* calibration as well (:func:`drillrig.comparison.residual.describe_residual`
on both), and :func:`swallowed_by_calibration` takes each line found before: when the calibrated
model rose at the line (by ``min_db`` or more: the line is weaker after) or the line is gone, and
a model resonance (a peak of the model PSD near the line, in a signal that shows it) moved towards
the line's frequency, the line is marked ``swallowed_by_calibration`` — on the line the residual
after calibration still shows, or added from the residual before (its size then taken against
the model before calibration, whose response does not already make part of it).  A broadband
range after calibration that holds such a line says so in its hint.

:func:`baseline_before` is that model (the calibration's start, on its own model runs);
:func:`force_point` names the body a fixed line's force is probed at (:class:`~.residual.ForceProbe`).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from drillrig.comparison import metrics
from drillrig.comparison.ground_speed import peak_frequency
from drillrig.comparison.residual import Unexplained


def baseline_before(problem, calibration, target) -> tuple | None:
    """``(model PSD from 0 Hz (runs, signals, bins), parameters, effects)`` of the baseline
    ``calibration`` started from, on the fitting ``problem`` (:class:`~.calibrate.FitProblem`) and
    its ``target``; None when nothing was calibrated or that model failed."""
    from drillrig.comparison.model_pool import Failure

    if not calibration.keys:
        return None
    point = problem.point(np.asarray(calibration.start_z))
    (summaries,) = problem.summaries([point], desc="model before calibration")
    if isinstance(summaries, Failure):
        return None
    params = problem.base.with_overrides(dict(point.overrides)) if point.overrides else problem.base
    return target.ensemble_mean(summaries, band=False), params, point.effect_list()


def force_point(signals: Sequence[str]) -> str:
    """Where a force would make a fixed line seen in ``signals``: the boom when the boom's
    accelerometer shows it, else the subframe (the probe's two points)."""
    return "boom_z" if "boom_accel_z" in signals else "subframe_z"


def resonance_near(frequency_hz, model_db, line_hz: float, reach_hz: float, prominence_db: float = 3.0) -> float:
    """Sub-bin frequency (Hz) of the model's peak (prominence ≥ ``prominence_db``) nearest ``line_hz``
    in ``model_db`` (one run, dB), NaN when none lies within ``reach_hz``."""
    f = np.asarray(frequency_hz, dtype=float)
    y = np.asarray(model_db, dtype=float)
    idx = metrics.find_psd_peaks(f, y, prominence_db, (line_hz - reach_hz, line_hz + reach_hz))
    if idx.size == 0:
        return float("nan")
    j = int(idx[np.argmin(np.abs(f[idx] - line_hz))])
    return peak_frequency(f, y, j, 1.0).frequency_hz


def resonance_shift(frequency_hz, before_db, after_db, line_hz: float, reach_hz: float) -> tuple[float, float]:
    """The model resonance nearest ``line_hz`` before calibration and the same resonance after it
    (the after-model's peak nearest the before one), Hz; NaN where there is none."""
    fb = resonance_near(frequency_hz, before_db, line_hz, reach_hz)
    if not np.isfinite(fb):
        return fb, fb
    return fb, resonance_near(frequency_hz, after_db, fb, reach_hz)


def _same_line(a: Unexplained, b: Unexplained, frequency_tolerance_hz: float, wavelength_tolerance: float) -> bool:
    if a.kind != b.kind:
        return False
    if a.kind == "speed_proportional":
        return abs(a.wavelength_m / b.wavelength_m - 1) <= wavelength_tolerance
    return abs(a.frequency_hz - b.frequency_hz) <= max(frequency_tolerance_hz, 0.06 * b.frequency_hz)


def swallowed_by_calibration(frequency_hz, before_db: Mapping[str, np.ndarray], after_db: Mapping[str, np.ndarray],
                             before_items: Sequence[Unexplained], after_items: Sequence[Unexplained], *,
                             min_db: float = 1.0, frequency_tolerance_hz: float = 0.3,
                             wavelength_tolerance: float = 0.08) -> list[Unexplained]:
    """``after_items`` (the residual against the calibrated model) with the lines of ``before_items``
    (against the baseline before calibration) that the calibration took in marked, or added when the
    residual after no longer shows them (module docstring).

    ``before_db``, ``after_db``: the model levels ``{signal: (n_runs, n_bins)}`` (dB) on
    ``frequency_hz``.  Per signal and run where the line was seen, the resonance is the model's peak
    within ``max(1 Hz, 30 %)`` of the line; it moved towards the line when it came closer by a
    quarter bin or more (median over the runs).  ``swallowed_by_calibration`` holds ``signal``,
    ``resonance_before_hz``, ``resonance_after_hz``, ``model_rose_db`` (median over the line's runs
    and signals, at its frequency), ``excess_before_db`` and ``seen_after``."""
    f = np.asarray(frequency_hz, dtype=float)
    df = float(f[1] - f[0])
    out = list(after_items)
    for line in before_items:
        if line.kind == "broadband":
            continue
        seen = [(s, i, fr) for s, row in line.per_signal.items() for i, fr in enumerate(row["frequency_hz"])
                if np.isfinite(fr)]
        rose = float(np.median([after_db[s][i][np.argmin(np.abs(f - fr))] - before_db[s][i][np.argmin(np.abs(f - fr))]
                                for s, i, fr in seen]))
        after = next((u for u in out if _same_line(u, line, frequency_tolerance_hz, wavelength_tolerance)), None)
        if after is not None and rose < min_db:
            continue    # the calibrated model leaves the line as it was
        best = None
        for s in line.per_signal:
            moves, shifts = [], []
            for s2, i, fr in seen:
                if s2 != s:
                    continue
                fb, fa = resonance_shift(f, before_db[s][i], after_db[s][i], fr, max(1.0, 0.3 * fr))
                if np.isfinite(fa):
                    moves.append(abs(fb - fr) - abs(fa - fr))
                    shifts.append((fb, fa))
            if moves and np.median(moves) >= df / 4 and (best is None or np.median(moves) > best[0]):
                fb, fa = np.median(shifts, axis=0)
                best = (float(np.median(moves)), s, float(fb), float(fa))
        if best is None:
            continue    # weaker, but no resonance moved to it: a level change, not a swallowed line
        _, s, fb, fa = best
        info = {"signal": s, "resonance_before_hz": fb, "resonance_after_hz": fa, "model_rose_db": rose,
                "line_hz": line.frequency_hz, "excess_before_db": line.excess_db, "seen_after": after is not None}
        # a fixed line's hint beside a resonance ("a mistuned baseline?") is what the calibration acted
        # on; a moving line's machine-length hint still holds
        if after is None:
            after = replace(line, input_estimate=None)
            out.append(after)
        after.swallowed_by_calibration = info
        if after.kind == "fixed_frequency":
            after.hint = ""
        for u in out:
            if u.kind == "broadband" and u.band_hz[0] <= line.frequency_hz < u.band_hz[1]:
                u.hint = (f"holds the {line.frequency_hz:.2f} Hz line the calibration took in (above)"
                          + (f"; {u.hint}" if u.hint else ""))
    lines = [u for u in out if u.kind != "broadband"]
    return (sorted(lines, key=lambda u: (u.kind != "speed_proportional", -u.excess_db))
            + [u for u in out if u.kind == "broadband"])
