"""What the model does not explain: the residual between measured and model spectra (issue 9 §4).

:func:`describe_residual` reads the residual ``d = measured − model`` (dB) of several signals
over runs at several speeds and describes what is left:

* **lines** — local maxima of ``d`` that stand out of their surroundings by at least
  ``min_line_db`` and ``z_line`` standard uncertainties, and lie that far above the model too.
  Each is located to a fraction of a bin (:func:`drillrig.comparison.ground_speed.peak_frequency`
  on ``d``, with its uncertainty) and followed across runs
  (:func:`drillrig.comparison.peaks_tracking.track_peaks`): a line whose wavelength ``λ = k v / f``
  stays put is ``speed_proportional`` (``k`` the ground-speed factor, 1 unless given), one whose
  frequency stays put is ``fixed_frequency``; with every run at one speed the two cannot be told
  apart, and such a line is ``fixed_frequency`` marked ``one_speed``, with the wavelength it would
  have there and a machine length it matches as its hint.  A line must be seen in ``min_runs`` runs.  The
  signals of one run see the same input, so their estimates are averaged per run without a
  √n gain (:func:`~drillrig.comparison.ground_speed.combine_correlated`); the runs are combined
  by inverse variance, the uncertainty scaled up by the Birge ratio when the runs scatter more
  than their precision (and by the ground-speed factor's own uncertainty).  The χ² scatter is
  taken for the line too (a random, narrow-band input); for a deterministic one (a sinusoidal
  undulation, an engine) that over-states the frequency uncertainty by up to 2×.  Peaks within 4
  resolution bins of 0 Hz, skewed by the Welch segments' mean removal, locate a line only when
  it has no others.
* **weak lines, on the runs together** — a speed-proportional line below the single-run floor in
  every run (a 1.5 mm packer run-out: 2–4 dB per run) still stands out when the runs are read at
  one wavelength: :func:`stacked_line_statistic` sums each run's excess at ``k v / λ`` (over the
  higher of the median residuals either side of it — the side that fits near the band's ends, so
  a slow run's line below 2 Hz counts — in sd units, at most 3) over the runs,
  ``Z(λ) = Σ z_i / √n``, for every ``λ`` the band allows and every signal.  The threshold is the
  ``1 − alpha_stacked`` quantile of the largest ``Z`` over the whole search on the residual of a
  right model with the bins' correlation (Monte Carlo), so the look-elsewhere effect is in it.
  That residual is measured − model of two Welch estimates when their dof are given — Fisher's z,
  whose upper tail the model ensemble's chance notches make heavier than a Gaussian's of the
  same sd: on a Gaussian null, pure-noise runs of 16 s against one 12-s model run reported a line
  in 18.5 % of the data sets, on Fisher's z in 9 % (its two searches about 5 % each) — and
  Gaussian of the sd otherwise.  Such a line is
  marked ``stacked``.  The same statistic reads
  every run at one *fixed* frequency (on a half-bin grid), so a force at a fixed frequency that
  is weak in each run, or sits on a resonance's shoulder where no single run shows a local maximum
  of its own, is a line with its frequency (located to a fraction of a bin, as above) rather than
  part of a broadband excess.  One threshold covers both grids and every signal (the null's largest
  ``Z`` over all of them), so the two searches together keep ``alpha_stacked``; a line is in every
  signal that passes at its key, their estimates combined per run as correlated.
* **broadband excess** — 1 Hz bands (the bins of every line found, weak ones too, left out) whose mean residual exceeds
  ``min_broadband_db`` and ``z_broadband`` times its standard error (bin correlation included)
  in at least ``min_runs`` runs, merged into frequency ranges; with three or more speeds the
  trend with speed is reported (growing: impulsive inputs).

``sigma_db`` is the per-bin standard uncertainty of ``d``: the measured Welch estimate's χ²
scatter and the model ensemble's spread in quadrature; ``extra_sigma_db`` adds a systematic
part (e.g. the ±0.58 dB run-to-run variability of thesis §4.2.5, or a calibration's residual
misfit).

A known machine length that matches a line's wavelength (within its uncertainty) is a
**hint** — "matches the packer-wheel circumference: run-out?" — never an explanation: whether
an effect of the library produces the line is for a fit to decide (``drillrig.diagnosis.runs``).

:func:`estimate_input_size` says how large the missing input would be, through the model's own
response: it simulates the runs' conditions with and without a probe of known size — a
sinusoidal terrain profile of the line's wavelength on the terrain tracks
(:class:`TerrainProbe`), or a sinusoidal force at the line's frequency (:class:`ForceProbe`) —
over common terrain seeds, and scales the probe by ``sqrt(excess line power / probe line
power)`` per run and signal.  The probes are effects given by import path; they are not
registered, so diagnose never takes one for a candidate.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy import stats
from scipy.signal import find_peaks

from drillrig.comparison import likelihood, metrics, peaks_tracking
from drillrig.comparison.ground_speed import combine_correlated, machine_length_keys, peak_frequency
from drillrig.comparison.result import plain
from drillrig.simulation.effects import Effect
from drillrig.utils.errors import DrillrigError

KINDS = ("speed_proportional", "fixed_frequency", "broadband")
TERRAIN_TRACKS = ("walking_axle", "tail_wheel", "opener_1", "opener_2", "opener_3")
# what a matching machine length suggests (keys of drillrig.simulation.parameters.machine_lengths_m)
LENGTH_HINTS = {
    "furrow_spacing_along_travel": "a furrow input stronger than modelled, or soil strength tied to the furrows",
    "opener_packer_distance": "an opener-packer feedback stronger than modelled",
    "packer_wheel_circumference": "packer-wheel run-out or an out-of-round packer",
    "walking_axle_wheel_circumference": "walking-axle wheel run-out or an out-of-round tire",
    "tail_wheel_circumference": "tail-wheel run-out or an out-of-round tire",
}


@dataclass
class Unexplained:
    """One feature of the residual that the model does not reproduce.

    ``frequency_hz``: a fixed line's frequency; a speed-proportional line's median frequency over
    its runs (``run_frequencies_hz`` per run, NaN where unseen); a broadband range's centre
    (``band_hz`` its edges).  ``excess_db``: the largest over ``signals`` of the median excess over
    runs; ``per_signal[signal]``: ``excess_db``, ``z`` and ``frequency_hz`` per run (NaN where not
    seen).  ``input_estimate``: filled by :func:`estimate_input_size` (or ``{"failed"|"skipped": why}``);
    ``swallowed_by_calibration``: the resonance a calibration moved towards the line
    (:func:`drillrig.comparison.lines.swallowed_by_calibration`).
    """

    kind: str
    signals: tuple[str, ...]
    excess_db: float
    frequency_hz: float
    frequency_uncertainty_hz: float = float("nan")
    wavelength_m: float = float("nan")
    wavelength_uncertainty_m: float = float("nan")
    band_hz: tuple[float, float] | None = None
    runs: tuple[int, ...] = ()
    run_frequencies_hz: tuple[float, ...] = ()
    per_signal: dict = field(default_factory=dict)
    slope_db_per_mps: float = float("nan")
    hint: str = ""
    input_estimate: dict | None = None
    stacked: bool = False       # found on the runs together, below the single-run floor in each
    one_speed: bool = False     # every run at one speed: fixed or moving with speed cannot be told
    swallowed_by_calibration: dict | None = None

    def sentence(self) -> str:
        sig = ", ".join(self.signals)
        if self.kind == "speed_proportional":
            what = (f"a line moving with speed, wavelength {self.wavelength_m:.3f} ± "
                    f"{self.wavelength_uncertainty_m:.3f} m "
                    f"({', '.join(f'{f:.2f}' for f in self.run_frequencies_hz if np.isfinite(f))} Hz)")
        elif self.kind == "fixed_frequency" and self.one_speed:
            what = (f"a line at {self.frequency_hz:.2f} ± {self.frequency_uncertainty_hz:.2f} Hz (every run at one "
                    f"speed, so fixed or moving with speed cannot be told; moving with speed it would be a "
                    f"wavelength of {self.wavelength_m:.3f} m; runs at other speeds tell)")
        elif self.kind == "fixed_frequency":
            what = f"a line at a fixed {self.frequency_hz:.2f} ± {self.frequency_uncertainty_hz:.2f} Hz"
        else:
            what = f"broadband excess over {self.band_hz[0]:g}–{self.band_hz[1]:g} Hz"
            if np.isfinite(self.slope_db_per_mps):
                what += f" ({self.slope_db_per_mps:+.1f} dB per m/s)"
        sw = self.swallowed_by_calibration
        model = "the model before calibration" if sw and not sw["seen_after"] else "the model"
        out = f"unexplained: {what}, up to {self.excess_db:.1f} dB above {model} in {sig}"
        if self.stacked:
            out += " (weak: seen on the runs together, not in any run alone)"
        if sw:
            out += (f"; the calibration moved the model's resonance in {sw['signal']} from "
                    f"{sw['resonance_before_hz']:.2f} to {sw['resonance_after_hz']:.2f} Hz towards this line (the "
                    f"model rose {sw['model_rose_db']:.1f} dB at it), so the calibration took in part of an input "
                    f"outside the library" + ("" if sw["seen_after"] else ", and the calibrated model's residual "
                                                                          "no longer shows it as a line"))
        e = self.input_estimate
        if e and "value" in e:
            out += (f"; as {e['quantity']} about {e['value']:.3g} {e['units']} (within a factor "
                    f"{e['uncertainty_factor']:.2g}, {e['where']})")
        elif e:
            out += f"; not sized: {e.get('failed') or e.get('skipped')}"
        return out + (f" — hint: {self.hint}" if self.hint else "")

    def to_json(self) -> dict:
        d = asdict(self)
        d["signals"] = list(self.signals)
        return plain(d)


# ------------------------------------------------------------------------------------------
# describing the residual
# ------------------------------------------------------------------------------------------
def _per_signal(x, signals, shape, what):
    """``x`` (scalar, array broadcastable to ``shape``, or {signal: that}) → {signal: array of ``shape``}."""
    out = {}
    for sig in signals:
        v = x[sig] if isinstance(x, Mapping) else x
        try:
            out[sig] = np.broadcast_to(np.asarray(v, dtype=float), shape)
        except ValueError:
            raise DrillrigError(f"describe_residual: {what} of {sig!r} has shape {np.shape(v)}, expected "
                                f"something broadcastable to (runs, bins) = {shape}") from None
    return out


@dataclass(frozen=True)
class _Peak:
    signal: str
    run: int
    frequency_hz: float
    uncertainty_hz: float
    excess_db: float
    z: float
    index: int


def _combine(values, sigmas, groups):
    """Inverse-variance mean over groups (within a group :func:`combine_correlated`) with the Birge ratio."""
    per = [combine_correlated(np.asarray(values)[m], np.asarray(sigmas)[m])
           for m in (np.array([x == g for x in groups]) for g in sorted(set(groups)))]
    v, s = np.array(per).T
    w = 1 / s**2
    mean = float(np.sum(w * v) / w.sum())
    birge = float(np.sqrt(np.sum(w * (v - mean) ** 2) / (v.size - 1))) if v.size > 1 else 1.0
    return mean, float(max(1.0, birge) / np.sqrt(w.sum()))


def _model_resonances(f, model_db, speeds, signals, band_hz, prominence_db=3.0):
    """Frequencies of model peaks that stay put across the runs (the model's resonances)."""
    out = []
    for sig in signals:
        per_run = [f[metrics.find_psd_peaks(f, model_db[sig][i], prominence_db, band_hz)] for i in range(len(speeds))]
        for tr in peaks_tracking.track_peaks(speeds, per_run):
            if tr.kind == "fixed":
                out.append(float(np.median([fr for _, fr in tr.members])))
    return sorted(out)


def describe_residual(frequency_hz, measured_db: Mapping[str, np.ndarray], model_db: Mapping[str, np.ndarray],
                      sigma_db, speeds_mps: Sequence[float], known_lengths_m: Mapping[str, float], *,
                      signals: Sequence[str] | None = None, band_hz: tuple[float, float] = (0.5, 15.0),
                      resolution_hz: float | None = None, window: str = "hann", extra_sigma_db: float = 0.0,
                      z_line: float = 3.0, min_line_db: float = 3.0, z_broadband: float = 3.0,
                      min_broadband_db: float = 2.0, min_runs: int = 2, wavelength_tolerance: float = 0.08,
                      frequency_tolerance_hz: float = 0.3, line_half_width_hz: float = 1.0,
                      ground_speed_factor=None, hint_tolerance: float = 0.02, alpha_stacked: float = 0.05,
                      min_stacked_db: float = 1.0, dof=None) -> list[Unexplained]:
    """Describe the residual ``measured_db − model_db`` over runs at several speeds (module docstring).

    ``measured_db``, ``model_db``: ``{signal: (n_runs, n_bins)}`` levels (dB) on ``frequency_hz``;
    ``sigma_db``: per-bin standard uncertainty of their difference (scalar, per run, per bin, or
    ``{signal: …}``; None with ``dof``: from it); ``dof``: ``(ν measured, μ model)``, scalars or per
    run, when both sides are Welch estimates — the difference is then Fisher's z, whose tails are
    heavier than a Gaussian's of the same sd at few dof, and the single-run floor (the Gaussian
    tail of ``z_line``) and the null of the search on the runs together are drawn from it
    (:func:`~drillrig.comparison.likelihood.log_ratio_isf_db`,
    :func:`~drillrig.comparison.likelihood.log_ratio_noise_db`); None: Gaussian; ``speeds_mps``: each
    run's set speed; ``known_lengths_m``: name → length for the hints
    (:func:`drillrig.simulation.parameters.machine_lengths_m`); ``alpha_stacked``: the chance that noise
    alone makes a weak line found on the runs together (``0``: no such search), whose excess must
    also reach ``min_stacked_db`` in the mean over its runs;
    ``ground_speed_factor``: a :class:`~drillrig.comparison.ground_speed.GroundSpeedFactor` or a
    number (true / set speed) for the wavelengths.  A length within ``max(hint_tolerance, 2 σ)``
    (relative) of a line's wavelength, or of one of its first three subharmonics, makes its hint.
    A line stands ``min_line_db`` out of the residual within ``± line_half_width_hz`` (so the top of
    a broad excess is not a line).  Returns lines (speed-proportional first) then broadband ranges,
    each largest excess first.
    """
    f = np.asarray(frequency_hz, dtype=float)
    speeds = np.asarray(speeds_mps, dtype=float)
    sigs = list(signals or measured_db)
    missing = [s for s in sigs if s not in measured_db or s not in model_db]
    if missing:
        raise DrillrigError(f"describe_residual: signal(s) {missing} missing from the measured or the model levels; "
                            f"measured has {sorted(measured_db)}, model {sorted(model_db)}")
    shape = (speeds.size, f.size)
    meas = _per_signal({s: np.asarray(measured_db[s], float)[:, : f.size] for s in sigs}, sigs, shape, "measured_db")
    model = _per_signal({s: np.asarray(model_db[s], float)[:, : f.size] for s in sigs}, sigs, shape, "model_db")
    if dof is not None:
        nu, mu = (np.broadcast_to(np.asarray(x, dtype=float).reshape(-1), speeds.shape) for x in dof)
        dof = (nu, mu)
        if sigma_db is None:
            sigma_db = np.hypot(metrics.db_std(nu), metrics.db_std(mu))[:, None]
    elif sigma_db is None:
        raise DrillrigError("describe_residual: give sigma_db, or dof to derive it from")
    sig_bin = _per_signal(sigma_db, sigs, shape, "sigma_db")
    sd_total = {s: np.sqrt(sig_bin[s] ** 2 + extra_sigma_db**2) for s in sigs}     # (runs, bins)
    # a single-run line reaches the Gaussian tail of z_line sd in the residual's own distribution
    if dof is None:
        floor_db = {s: z_line * sd_total[s] for s in sigs}
    else:
        tail = likelihood.log_ratio_isf_db(stats.norm.sf(z_line), *dof)[:, None]
        floor_db = {s: np.broadcast_to(np.hypot(tail, z_line * extra_sigma_db), shape) for s in sigs}
    df = float(f[1] - f[0])
    r = metrics.bin_correlation(resolution_hz or df, df, window)
    if ground_speed_factor is None:
        k, k_unc = 1.0, 0.0
    elif hasattr(ground_speed_factor, "value"):
        k, k_unc = float(ground_speed_factor.value), float(ground_speed_factor.uncertainty)
    else:
        k, k_unc = float(ground_speed_factor), 0.0
    in_band = (f >= band_hz[0]) & (f < band_hz[1])

    # -- lines ------------------------------------------------------------------------------
    peaks: dict[str, list[list[_Peak]]] = {s: [[] for _ in speeds] for s in sigs}
    for s in sigs:
        for i in range(speeds.size):
            d = meas[s][i] - model[s][i]
            sd, floor = sd_total[s][i], floor_db[s][i]
            # prominence within ±line_half_width_hz: a line stands out of its neighbourhood (not a plateau's top)
            idx, props = find_peaks(d, prominence=min_line_db, wlen=2 * int(round(line_half_width_hz / df)) + 1)
            meas_max = set(find_peaks(meas[s][i])[0].tolist())
            for j, prom in zip(idx, props["prominences"]):
                if not in_band[j] or prom < floor[j] or d[j] < max(min_line_db, floor[j]):
                    continue
                if not meas_max & {j - 1, j, j + 1}:
                    continue    # no line in the measurement: the model has a notch there
                pk = _locate(f, meas[s][i], model[s][i], j, sd, r)
                peaks[s][i].append(_Peak(s, i, pk.frequency_hz, pk.uncertainty_hz, float(d[j]), float(d[j] / sd[j]), j))
    groups = _group_lines([p for s in sigs for run in peaks[s] for p in run], speeds, k, wavelength_tolerance,
                          frequency_tolerance_hz, min_runs)
    stacked_groups = []
    one_speed = len(set(speeds.tolist())) < 2
    if alpha_stacked > 0:
        stacked_groups = _weak_line_groups(f, meas, model, sd_total, groups, speeds, k, band_hz, r,
                                           wavelength_tolerance, frequency_tolerance_hz, alpha_stacked, min_runs,
                                           min_stacked_db, one_speed, _null_noise(sd_total, dof, extra_sigma_db))
    resonances = None
    out = []
    for (kind, members), stacked in [(g, False) for g in groups] + [(g, True) for g in stacked_groups]:
        runs = sorted({p.run for p in members})
        run_f = []
        for i in range(speeds.size):
            fi = [p.frequency_hz for p in members if p.run == i]
            run_f.append(float(np.mean(fi)) if fi else float("nan"))
        per_signal = {}
        for s in sorted({p.signal for p in members}, key=sigs.index):
            row = {"excess_db": [float("nan")] * speeds.size, "z": [float("nan")] * speeds.size,
                   "frequency_hz": [float("nan")] * speeds.size}
            for p in members:
                if p.signal == s:
                    row["excess_db"][p.run], row["z"][p.run] = p.excess_db, p.z
                    row["frequency_hz"][p.run] = p.frequency_hz
            per_signal[s] = row
        excess = max(float(np.nanmedian(v["excess_db"])) for v in per_signal.values())
        item = Unexplained(kind=kind, signals=tuple(per_signal), excess_db=excess,
                           frequency_hz=float(np.nanmedian(run_f)), runs=tuple(runs), run_frequencies_hz=tuple(run_f),
                           per_signal=per_signal, stacked=stacked)
        # within 4 resolution bins of 0 Hz the Welch segments' mean removal skews a peak upwards, and
        # an estimate more than a bin from its own residual peak was pulled there (by a resonance
        # the model has at another level): such members locate the line only when there are no others
        located = [p for p in members if p.frequency_hz >= 4 * (resolution_hz or df)
                   and abs(p.frequency_hz - f[p.index]) <= df] or members
        if kind == "speed_proportional":
            lam = [k * speeds[p.run] / p.frequency_hz for p in located]
            lam_u = [lv * p.uncertainty_hz / p.frequency_hz for lv, p in zip(lam, located)]
            value, unc = _combine(lam, lam_u, [p.run for p in located])
            item.wavelength_m = value
            item.wavelength_uncertainty_m = float(np.hypot(unc, value * k_unc / k))
            item.hint = _length_hint(value, item.wavelength_uncertainty_m, known_lengths_m, hint_tolerance)
        else:
            value, unc = _combine([p.frequency_hz for p in located], [p.uncertainty_hz for p in located],
                                  [p.run for p in located])
            item.frequency_hz, item.frequency_uncertainty_hz = value, unc
            if one_speed:   # either kind: its wavelength there, and a machine length it matches as the hint
                item.one_speed = True
                item.wavelength_m = k * float(speeds[0]) / value
                item.wavelength_uncertainty_m = float(np.hypot(item.wavelength_m * unc / value,
                                                               item.wavelength_m * k_unc / k))
                item.hint = _length_hint(item.wavelength_m, item.wavelength_uncertainty_m, known_lengths_m,
                                         hint_tolerance)
            else:
                if resonances is None:
                    resonances = _model_resonances(f, model, speeds, sigs, band_hz)
                item.hint = _fixed_hint(value, resonances, meas, model, f, members, min_line_db)
        out.append(item)

    # -- broadband --------------------------------------------------------------------------
    # a line is left out where it is in every run and signal, seen there or not (a fixed line on a
    # resonance's shoulder is not a local maximum in every run, and would make a broadband excess there)
    on_lines = np.zeros((speeds.size, f.size), bool)
    for item in out:
        key = item.wavelength_m if item.kind == "speed_proportional" else item.frequency_hz
        on_lines |= _line_bins(f, speeds, k, item.kind, key)
    line_bins = [set(np.flatnonzero(row).tolist()) for row in on_lines]
    bands = metrics.band_edges(band_hz, 1.0)
    masks = metrics.band_masks(f, bands)
    ranges = []   # (signal, lo, hi, per-run mean excess, per-run z)
    for s in sigs:
        mean = np.full((speeds.size, len(bands)), np.nan)
        zval = np.full_like(mean, np.nan)
        for i in range(speeds.size):
            d = meas[s][i] - model[s][i]
            for b, m in enumerate(masks):
                sel = np.flatnonzero(m)
                sel = np.array([j for j in sel if j not in line_bins[i]], dtype=int)
                if sel.size == 0:
                    continue
                C = metrics._correlation_matrix(sel.size, r) if np.all(np.diff(sel) == 1) else np.eye(sel.size)
                sd = sig_bin[s][i][sel]
                se = float(np.sqrt(sd @ C @ sd)) / sel.size
                mean[i, b] = float(np.mean(d[sel]))
                zval[i, b] = mean[i, b] / np.hypot(se, extra_sigma_db)
        flagged = (mean > min_broadband_db) & (zval > z_broadband)
        count = flagged.sum(axis=0)
        for start, stop, _ in metrics.merge_runs((count >= min_runs).astype(int)):
            lo, hi = bands[start][0], bands[stop - 1][1]
            sel = np.flatnonzero(np.any(masks[start:stop], axis=0))
            per_run = [float(np.mean([meas[s][i][j] - model[s][i][j] for j in sel if j not in line_bins[i]] or
                                     [np.nan])) for i in range(speeds.size)]
            zs = [float(max(row[np.isfinite(row)], default=np.nan)) for row in zval[:, start:stop]]
            ranges.append((s, lo, hi, per_run, zs))
    merged: list[list] = []
    for s, lo, hi, per_run, zs in sorted(ranges, key=lambda t: t[1]):
        for g in merged:
            if lo < g[1] and hi > g[0]:
                g[0], g[1] = min(g[0], lo), max(g[1], hi)
                g[2].append((s, lo, hi, per_run, zs))
                break
        else:
            merged.append([lo, hi, [(s, lo, hi, per_run, zs)]])
    broadband = []
    for lo, hi, members in merged:
        per_signal = {s: {"band_hz": [a, b], "excess_db": pr, "z": zs} for s, a, b, pr, zs in members}
        excess = max(float(np.nanmedian(v["excess_db"])) for v in per_signal.values())
        runs = tuple(sorted({i for v in per_signal.values() for i, e in enumerate(v["excess_db"])
                             if np.isfinite(e) and e > min_broadband_db}))
        item = Unexplained(kind="broadband", signals=tuple(sorted(per_signal, key=sigs.index)), excess_db=excess,
                           frequency_hz=0.5 * (lo + hi), band_hz=(lo, hi), runs=runs, per_signal=per_signal)
        if len(set(speeds)) >= 3:
            ex = np.array([v["excess_db"] for v in per_signal.values()], dtype=float)
            ok = np.isfinite(ex).any(axis=0)
            e = np.array([np.mean(col[np.isfinite(col)]) if o else np.nan for col, o in zip(ex.T, ok)])
            if ok.sum() >= 3:
                lr = stats.linregress(speeds[ok], e[ok])
                item.slope_db_per_mps = float(lr.slope)
                p_one = lr.pvalue / 2 if lr.slope > 0 else 1 - lr.pvalue / 2
                if p_one < 0.1:
                    item.hint = "grows with speed: impulsive inputs (stones, residue clumps)?"
        broadband.append(item)

    lines = sorted(out, key=lambda u: (u.kind != "speed_proportional", -u.excess_db))
    return lines + sorted(broadband, key=lambda u: -u.excess_db)


def _locate(f, meas_db, model_db, j: int, sd, r):
    """Sub-bin frequency of the line at bin ``j`` of one run's residual, on the excess power, so the
    model's slope does not pull it (its dB scatter grows where the model's power is most of the
    measured)."""
    p_meas, p_model = metrics.from_db(meas_db), metrics.from_db(model_db)
    excess = np.maximum(p_meas - p_model, p_meas * 1e-3)
    return peak_frequency(f, metrics.to_db(excess), j, sd, r, background=p_model)


def _null_noise(sd, dof, extra_sigma_db: float):
    """``draw(rng, signal, correlated_normal)`` → the residual (n, runs, bins; dB) of a right model:
    Gaussian of ``sd[signal]`` (``dof`` None) or Fisher's z at ``dof`` plus a Gaussian of ``extra_sigma_db``,
    from ``correlated_normal(rng, n)`` (standard normals with the bins' correlation)."""
    def draw(rng, s, n, correlated_normal):
        if dof is None:
            return correlated_normal(rng, n) * sd[s]
        nu, mu = (x[:, None] for x in dof)
        out = likelihood.log_ratio_noise_db(correlated_normal(rng, n), correlated_normal(rng, n), nu, mu)
        return out + correlated_normal(rng, n) * extra_sigma_db if extra_sigma_db else out
    return draw


def _weak_line_groups(f, meas, model, sd, groups, speeds, k, band_hz, r, wavelength_tolerance,
                      frequency_tolerance_hz, alpha, min_runs, min_db, one_speed, draw_null):
    """The weak lines of :func:`_stacked_lines` as ``(kind, [_Peak, …])`` groups (located as the
    single-run lines are), away from the lines ``groups`` the single runs found."""
    centres = [(kind, float(np.median([k * speeds[p.run] / p.frequency_hz if kind == "speed_proportional"
                                       else p.frequency_hz for p in m]))) for kind, m in groups]
    known = {kind: [c for kd, c in centres if kd == kind] for kind in ("speed_proportional", "fixed_frequency")}
    # a found line is where it is in every run and signal, seen there or not: no weak line of the
    # other kind may be made of its bins
    on_lines = np.zeros((speeds.size, f.size), bool)
    for kind, centre in centres:
        on_lines |= _line_bins(f, speeds, k, kind, centre)
    excluded = {s: on_lines for s in meas}
    searches = [] if one_speed else [_wavelength_search(f, speeds, k, band_hz, wavelength_tolerance)]
    searches.append(_frequency_search(f, speeds.size, band_hz, frequency_tolerance_hz))
    out = []
    for kind, members in _stacked_lines(f, {s: meas[s] - model[s] for s in meas}, sd, band_hz, r, searches, known,
                                        excluded, alpha, min_runs, min_db, draw_null):
        located = []
        for s, i, j, e, z in members:
            pk = _locate(f, meas[s][i], model[s][i], j, sd[s][i], r)
            located.append(_Peak(s, i, pk.frequency_hz, pk.uncertainty_hz, e, z, j))
        out.append((kind, located))
    return out


def _line_bins(f, speeds, k: float, kind: str, centre: float, half_bins: int = 3) -> np.ndarray:
    """(runs, bins): the bins within ``half_bins`` of a line in each run — at ``centre`` Hz (fixed)
    or at ``k v / centre`` (speed-proportional, ``centre`` its wavelength)."""
    df = float(f[1] - f[0])
    at = k * np.asarray(speeds, float) / centre if kind == "speed_proportional" else np.full(len(speeds), centre)
    return np.abs(f[None, :] - at[:, None]) <= half_bins * df + 1e-9


def stacked_line_statistic(d, sd, frequency_hz, run_frequencies_hz, background_bins: int, cap: float = 3.0,
                           excluded=None):
    """``Z`` of a line at ``run_frequencies_hz`` (n_λ, runs; NaN where a run has none) in residuals ``d``
    (..., runs, bins; dB) of per-bin sd ``sd`` (runs, bins): each run's largest of the three bins
    nearest its frequency, less the higher of the median residuals over ``background_bins`` bins on
    either side (the nearest two left out; the one side that fits where the other would leave the
    bins, so a slow run's line below 2 Hz counts), in sd units and at most ``cap`` (one strong run — a line of another
    kind crossing — does not make a weak line of all of them), summed over the runs with a
    frequency and divided by √n.  ``excluded`` (runs, bins): bins no run's line may sit on (the
    lines already found).  Returns ``(Z (..., n_λ), z (..., n_λ, runs), excess_db (..., n_λ, runs),
    bin (..., n_λ, runs), n (n_λ,))``."""
    f = np.asarray(frequency_hz, dtype=float)
    df = float(f[1] - f[0])
    fr = np.asarray(run_frequencies_hz, dtype=float)
    n_bins, w = f.size, int(background_bins)
    valid = np.isfinite(fr)
    j = np.where(valid, np.rint((np.nan_to_num(fr) - f[0]) / df), 0).astype(int)
    has_left, has_right = j - w >= 0, j + w < n_bins
    valid &= (j - 2 >= 0) & (j + 2 < n_bins) & (has_left | has_right)
    j = np.where(valid, j, w)
    if excluded is not None:
        valid &= ~np.asarray(excluded, bool)[np.arange(fr.shape[1])[None, :], j]
    near = np.array([-1, 0, 1])
    left, right = np.arange(-w, -2), np.arange(3, w + 1)
    runs = np.arange(fr.shape[1])[None, :, None]
    d = np.asarray(d, dtype=float)
    top = d[..., runs, j[..., None] + near]                           # (..., n_λ, runs, 3)
    best = np.argmax(top, axis=-1)
    peak = np.take_along_axis(top, best[..., None], axis=-1)[..., 0]
    # over the higher side's median: a line stands out of both sides, the edge of a step out of one
    def side(offsets, fits):
        idx = np.clip(j[..., None] + offsets, 0, n_bins - 1)
        return np.where(fits, np.median(d[..., runs, idx], axis=-1), -np.inf)
    excess = peak - np.maximum(side(left, has_left), side(right, has_right))
    z = np.where(valid, np.minimum(excess / np.asarray(sd, dtype=float)[np.arange(fr.shape[1])[None, :], j], cap), 0.0)
    n = valid.sum(axis=1)
    Z = z.sum(axis=-1) / np.sqrt(np.maximum(n, 1))
    return Z, z, np.where(valid, excess, np.nan), j + near[best], n


@dataclass(frozen=True)
class _Search:
    """One grid of the search on the runs together: ``key`` (a wavelength, m, or a frequency, Hz)
    per row, ``run_frequencies_hz`` (rows, runs; NaN where a run's line leaves the band), and the
    tolerance within which two keys are one line: ``tolerance`` relative or ``tolerance_abs``."""

    kind: str
    key: np.ndarray
    run_frequencies_hz: np.ndarray
    tolerance: float
    tolerance_abs: float = 0.0

    def near(self, a: float, b: float) -> bool:
        return abs(a - b) <= max(self.tolerance_abs, self.tolerance * abs(b))


def _search_floor_hz(f, band_hz) -> float:
    # within 4 bins of 0 Hz the Welch segments' mean removal skews the residual
    return max(band_hz[0], 4 * float(f[1] - f[0]))


def _wavelength_search(f, speeds, k, band_hz, tolerance) -> _Search:
    """Wavelengths ``λ = k v_max / f`` on a half-bin grid of the fastest run, each run at ``k v / λ``."""
    df = float(f[1] - f[0])
    lo_hz = _search_floor_hz(f, band_hz)
    lam = k * float(np.max(speeds)) / np.arange(lo_hz, band_hz[1], df / 2)
    fr = k * speeds[None, :] / lam[:, None]
    return _Search("speed_proportional", lam, np.where((fr >= lo_hz) & (fr < band_hz[1]), fr, np.nan), tolerance)


def _frequency_search(f, n_runs, band_hz, tolerance_hz) -> _Search:
    """Fixed frequencies on a half-bin grid, the same in every run; two within ``tolerance_hz`` (or
    6 %) are one line, as the single-run lines are grouped."""
    df = float(f[1] - f[0])
    fr = np.arange(_search_floor_hz(f, band_hz), band_hz[1], df / 2)
    return _Search("fixed_frequency", fr, np.repeat(fr[:, None], n_runs, axis=1), 0.06, tolerance_hz)


def _stacked_lines(f, d, sd, band_hz, r, searches: Sequence[_Search], known: Mapping[str, list[float]], excluded,
                   alpha, min_runs, min_db, draw_null, n_null: int = 400, max_lines: int = 3, seed: int = 0):
    """Weak lines found on the runs together (module docstring), over every grid of ``searches``
    and every signal under one look-elsewhere threshold: a list of ``(kind, [(signal, run, bin,
    excess_db, z), …])``, largest ``Z`` first.  A line is in every signal whose ``Z`` at its key
    passes (the signals of a run see one input: :func:`_combine` averages them per run without a
    √n gain), none within its search's tolerance of ``known[kind]`` (the lines the single runs
    found) or of each other, nor on the ``excluded`` bins ({signal: (runs, bins)})."""
    df = float(f[1] - f[0])
    w = 2 * max(int(round(1.0 / df)), 3)                              # ±2 Hz of background at 0.25 Hz
    sigs = list(d)
    n_runs, n_bins = next(iter(d.values())).shape
    # the threshold: the largest Z over every search, key and signal on a right model's residual
    # (``draw_null``: :func:`_null_noise`) with the bins' correlation
    L = np.linalg.cholesky(metrics._correlation_matrix(n_bins, r) + 1e-9 * np.eye(n_bins))

    def correlated_normal(rng, n):
        return rng.standard_normal((n, n_runs, n_bins)) @ L.T

    rng = np.random.default_rng(seed)
    null_max = np.full(n_null, -np.inf)
    for s in sigs:
        noise = draw_null(rng, s, n_null, correlated_normal)
        for g in searches:
            Z0, *_ = stacked_line_statistic(noise, sd[s], f, g.run_frequencies_hz, w)
            null_max = np.maximum(null_max, np.where(_ok(g.run_frequencies_hz, min_runs), Z0, -np.inf).max(axis=-1))
    threshold = float(np.quantile(null_max, 1 - alpha))
    found = []
    taken = {g.kind: list(known.get(g.kind, [])) for g in searches}
    used: set[tuple[int, int]] = set()
    options = []
    for g in searches:
        by_signal = {s: stacked_line_statistic(d[s], sd[s], f, g.run_frequencies_hz, w, excluded=excluded[s])
                     for s in sigs}
        # the mean excess over the runs with the line in the band (NaN elsewhere)
        passes = {s: (st[4] >= min_runs) & (st[0] > threshold)
                  & (np.nansum(st[2], axis=-1) / np.maximum(st[4], 1) >= min_db) for s, st in by_signal.items()}
        for s, (Z, _, _, _, n) in by_signal.items():
            for i in np.flatnonzero(passes[s]):
                options.append(((int(n[i]), float(Z[i])), g, i, by_signal, passes))
    # the line seen in the most runs first (then the largest Z), as the single runs' lines are
    # grouped: where a line of one kind crosses the other kind's keys, it is seen in fewer runs there
    for _, g, i, by_signal, passes in sorted(options, key=lambda o: o[0], reverse=True):
        if len(found) >= max_lines:
            break
        if any(g.near(g.key[i], t) for t in taken[g.kind]):
            continue
        members = []
        for s in sigs:
            if not passes[s][i]:
                continue
            _, z, excess, j, _ = by_signal[s]
            # a run's bin is one line's, in every signal: neighbouring keys snap to the same bins (the
            # nearest three), and a line of one kind crosses the other kind's keys
            members += [(s, run, int(j[i, run]), float(excess[i, run]), float(z[i, run])) for run in range(n_runs)
                        if np.isfinite(g.run_frequencies_hz[i, run]) and excess[i, run] > 0
                        and not any((run, int(j[i, run]) + o) in used for o in (-1, 0, 1))]
        if len({m[1] for m in members}) < min_runs:
            continue
        found.append((g.kind, members))
        taken[g.kind].append(float(g.key[i]))
        # the line is where it is in every run, seen there or not
        used.update((run, jj) for _, run, jj, _, _ in members)
        used.update((run, int(round((fr - f[0]) / df))) for run, fr in enumerate(g.run_frequencies_hz[i])
                    if np.isfinite(fr))
    return found


def _ok(run_frequencies_hz, min_runs: int) -> np.ndarray:
    """The wavelengths at which at least ``min_runs`` runs have their line in the band."""
    return np.isfinite(run_frequencies_hz).sum(axis=1) >= min_runs


def _group_lines(peaks: list[_Peak], speeds, k: float, wavelength_tolerance: float, frequency_tolerance_hz: float,
                 min_runs: int) -> list[tuple[str, list[_Peak]]]:
    """Residual peaks of every signal and run grouped into lines, greedily by the evidence for each.

    Every peak proposes two hypotheses: a fixed frequency (its own) and a wavelength (``k v / f``).
    A hypothesis is supported by the peaks of any signal that match it (a wavelength within
    ``wavelength_tolerance`` relative; a frequency within ``max(frequency_tolerance_hz, 6 %)``).
    The hypothesis seen in the most runs (then in the most signal-runs, then with the largest
    summed z) is taken, re-centred on its members, its peaks removed, and so on while one is seen
    in ``min_runs`` runs.  Runs at one speed cannot tell the kinds apart; with runs at two or more
    speeds a chance coincidence of the other kind is seen in fewer runs than the line itself.
    """
    free = list(peaks)
    groups = []

    def support(kind, key, pool):
        if kind == "speed_proportional":
            ok = [p for p in pool if abs(k * speeds[p.run] / p.frequency_hz / key - 1) <= wavelength_tolerance]
            dist = {id(p): abs(k * speeds[p.run] / p.frequency_hz / key - 1) for p in ok}
        else:
            tol = max(frequency_tolerance_hz, 0.06 * key)
            ok = [p for p in pool if abs(p.frequency_hz - key) <= tol]
            dist = {id(p): abs(p.frequency_hz - key) for p in ok}
        best: dict[tuple[str, int], _Peak] = {}   # one peak per signal and run: the closest
        for p in ok:
            q = best.get((p.signal, p.run))
            if q is None or dist[id(p)] < dist[id(q)]:
                best[p.signal, p.run] = p
        members = list(best.values())
        return (len({p.run for p in members}), len(members), sum(p.z for p in members)), members

    while free:
        options = []
        for p in free:
            for kind, key in (("speed_proportional", k * speeds[p.run] / p.frequency_hz),
                              ("fixed_frequency", p.frequency_hz)):
                score, members = support(kind, key, free)
                options.append((score, kind, members))
        score, kind, members = max(options, key=lambda o: (o[0], o[1] == "fixed_frequency"))
        if score[0] < min_runs:
            break
        centre = float(np.median([k * speeds[p.run] / p.frequency_hz if kind == "speed_proportional" else p.frequency_hz
                                  for p in members]))
        _, members = support(kind, centre, free)
        groups.append((kind, members))
        taken = {id(p) for p in members}
        free = [p for p in free if id(p) not in taken]
    return groups


def _length_hint(wavelength_m: float, uncertainty_m: float, lengths: Mapping[str, float], tolerance: float) -> str:
    from drillrig.simulation.parameters import MACHINE_LENGTH_LABELS

    tol = max(tolerance, 2 * uncertainty_m / wavelength_m)
    hit = peaks_tracking.match_length(wavelength_m, machine_length_keys(lengths), tol)
    if hit is None:
        return "no machine length matches: a field feature (undulation, old wheel tracks, a soil pattern)?"
    name, h, length = hit
    label = MACHINE_LENGTH_LABELS.get(name, name)
    what = f"the {label} ({length:.3f} m)" if h == 1 else f"harmonic {h} of the {label} ({length:.3f} m / {h})"
    off = abs(wavelength_m / (length / h) - 1)
    suggestion = LENGTH_HINTS.get(name, "an input tied to that length")
    return f"matches {what}, {off:.1%} off: {suggestion}?  A hint, not an explanation"


def _fixed_hint(f0, resonances, meas, model, f, members, min_db) -> str:
    near = [fr for fr in resonances if abs(fr - f0) <= max(0.5, 0.1 * f0)]
    if near:
        # a mistuned resonance leaves an excess on one side and a deficit on the other
        dips = []
        for p in members:
            d = meas[p.signal][p.run] - model[p.signal][p.run]
            around = np.abs(f - f0) <= max(1.0, 0.15 * f0)
            dips.append(float(np.min(d[around])))
        shifted = np.median(dips) < -min_db
        return (f"beside the model's {near[0]:.2f} Hz resonance"
                + (", with the model above the measurement next to it" if shifted else "")
                + ": a mistuned baseline (a mass or a stiffness) rather than a missing input?")
    return "a vibration at a fixed frequency (engine, fan, hydraulic pump, PTO)?"


# ------------------------------------------------------------------------------------------
# the size of the missing input, through the model's response to a probe
# ------------------------------------------------------------------------------------------
class TerrainProbe(Effect):
    """Probe (not registered): ``amplitude_m · sin(2π x / wavelength_m + φ)`` added to terrain tracks,
    the same phase on every track (a field undulation across the machine), faded in with the terrain."""

    name = "terrain_probe"
    parameters = {"wavelength_m": (1.0, 0.05, 50.0, "m"), "amplitude_m": (0.002, 0.0, 0.05, "m"),
                  "tracks": (0.0, 0.0, 31.0, "")}   # bit mask over TERRAIN_TRACKS; 0: all of them

    def apply(self, inputs, params, conditions, rng):
        mask = int(params["tracks"]) or (1 << len(TERRAIN_TRACKS)) - 1
        phase = rng.uniform(0.0, 2 * np.pi)
        z = params["amplitude_m"] * np.sin(2 * np.pi * inputs.x_m / params["wavelength_m"] + phase)
        for b, t in enumerate(TERRAIN_TRACKS):
            if mask >> b & 1:
                inputs.add_height(t, z * inputs.taper[t])


FORCE_POINTS = ("boom_z", "subframe_z")


class ForceProbe(Effect):
    """Probe (not registered): ``force_n · sin(2π f t)`` at a body point, faded in over the settling time."""

    name = "force_probe"
    parameters = {"frequency_hz": (5.0, 0.05, 50.0, "Hz"), "force_n": (100.0, 0.0, 1e5, "N"),
                  "point": (0.0, 0.0, len(FORCE_POINTS) - 1, "")}   # index into FORCE_POINTS

    def apply(self, inputs, params, conditions, rng):
        t = inputs.t_s
        fade = np.clip(t / 2.0, 0.0, 1.0)
        inputs.add_external_force(FORCE_POINTS[int(params["point"])],
                                  params["force_n"] * fade * np.sin(2 * np.pi * params["frequency_hz"] * t))


def track_mask(tracks: Sequence[str]) -> int:
    """The :class:`TerrainProbe` bit mask of ``tracks`` (names of :data:`TERRAIN_TRACKS`)."""
    unknown = [t for t in tracks if t not in TERRAIN_TRACKS]
    if unknown:
        raise DrillrigError(f"terrain probe: unknown track(s) {unknown}; known: {list(TERRAIN_TRACKS)}")
    return sum(1 << TERRAIN_TRACKS.index(t) for t in tracks)


def line_power(frequency_hz, psd, centre_hz: float, half_width_hz: float) -> float:
    """Power (units²) of a spectral line: the PSD summed over the bins within ``half_width_hz`` of ``centre_hz``."""
    f = np.asarray(frequency_hz, dtype=float)
    m = np.abs(f - centre_hz) <= half_width_hz
    return float(np.sum(np.asarray(psd, dtype=float)[m]) * (f[1] - f[0]))


def estimate_input_size(item: Unexplained, conditions: Sequence, frequency_hz, measured_db: Mapping[str, np.ndarray],
                        *, params=None, effects: Sequence = (), seeds: Sequence[int] = (0,),
                        probe_amplitude_m: float = 0.002, probe_force_n: float = 200.0,
                        tracks: Sequence[str] = TERRAIN_TRACKS, force_point: str = "boom_z",
                        resolution_hz: float = 0.25, overlap: float = 0.5, window: str = "hann",
                        half_width_bins: float = 2.5, workers: int | None = None, refine: bool = True) -> dict:
    """The size of the input that would make ``item``'s excess, through the model's response to a probe.

    ``conditions``: one :class:`~drillrig.simulation.Conditions` per run, as the model simulates it
    (its seed is replaced by each of ``seeds``); ``measured_db``: ``{signal: (n_runs, n_bins)}`` on
    ``frequency_hz``; ``params``/``effects``: the model (baseline parameter set, effects on).  A
    speed-proportional line gets a :class:`TerrainProbe` of ``probe_amplitude_m`` on ``tracks`` at the
    wavelength that puts it at the measured frequency in each simulated run; a fixed line a
    :class:`ForceProbe` of ``probe_force_n`` at ``force_point``.  Per signal, over the runs where
    the line was seen (a fixed line: every run, since a fixed input is in all of them):
    ``size = probe · sqrt(Σ (P_measured − g P_model) / Σ (P_probe − P_model))``, line powers over
    ``± half_width_bins`` bins, model powers the mean over ``seeds`` (common seeds with and without
    the probe), ``g`` the median measured/model PSD ratio 3–8 bins either side of the line (the
    model's misfit of the continuum there, which is no part of the line).  A probe that makes no
    line over the model's own is tried ten and a hundred times stronger; with ``refine`` a second
    probe at the first estimate's size is run when the two differ by more than a factor 2 (the
    response need not be linear).

    Returns (and stores in ``item.input_estimate``) ``{quantity, value, units, uncertainty_factor,
    where, per_signal, probe, plugin}``: ``value`` the geometric mean over the signals (``per_signal``
    each one's), each weighted by the runs that show the line in it, ``uncertainty_factor`` ``exp`` of
    their weighted log-spread (at least 1.1; 2 with one signal)."""
    from drillrig.comparison.targets import WelchSummary
    from drillrig.simulation import simulate_many

    if item.kind not in ("speed_proportional", "fixed_frequency"):
        raise DrillrigError(f"estimate_input_size: a {item.kind} excess has no single frequency or wavelength to probe")
    f = np.asarray(frequency_hz, dtype=float)
    conditions = list(conditions)
    if item.kind == "fixed_frequency":
        # a fixed input is in every run, seen there or not: sizing it on the runs where it was seen
        # would pick those where the noise lifted it (a weak line's size came out 4× too large)
        pairs = [(i, s) for s in item.per_signal for i in range(len(conditions))]
    else:
        pairs = [(i, s) for s, row in item.per_signal.items() for i, e in enumerate(row["excess_db"])
                 if np.isfinite(e)]
    runs = sorted({i for i, _ in pairs})
    if not runs:
        raise DrillrigError("estimate_input_size: the line is seen in no run")
    if max(runs) >= len(conditions):
        raise DrillrigError(f"estimate_input_size: the line is seen in run {max(runs)}, but only {len(conditions)} "
                            f"conditions were given")
    half = half_width_bins * resolution_hz
    line_f = {i: item.frequency_hz if item.kind == "fixed_frequency" else
              float(np.nanmean([item.per_signal[s]["frequency_hz"][i] for s in item.per_signal])) for i in runs}
    spatial = item.kind == "speed_proportional"
    if spatial:
        mask = track_mask(tracks)
        # the wavelength that puts the probe's line where the measured one is, at the simulated speeds
        lam = float(np.median([conditions[i].speed_mps / line_f[i] for i in runs]))
        where = "in phase on " + ("every terrain track" if set(tracks) == set(TERRAIN_TRACKS) else ", ".join(tracks))
    else:
        if force_point not in FORCE_POINTS:
            raise DrillrigError(f"estimate_input_size: unknown force point {force_point!r}; "
                                f"known: {list(FORCE_POINTS)}")
        where = f"at {force_point.replace('_', ' ')}"
    sigs = sorted({s for _, s in pairs})

    # the workers reduce each simulation to its Welch PSDs of the line's signals
    welch = WelchSummary(tuple(sigs), resolution_hz, overlap, window, slice(0, f.size))

    def mean_psds(effects_on):
        """{(run, signal): mean over seeds of the PSD} of the model with ``effects_on``."""
        psds = simulate_many(conds, workers=workers, params=params, effects=effects_on, transform=welch)
        return {(i, s): np.mean([p[k] for p in psds[n * len(seeds):(n + 1) * len(seeds)]], axis=0)
                for n, i in enumerate(runs) for k, s in enumerate(sigs)}

    conds = [replace(conditions[i], seed=int(sd), run_id=f"probe_r{i}_s{sd}") for i in runs for sd in seeds]
    base_psd = mean_psds(list(effects))
    df = float(f[1] - f[0])
    measured, base, level = {}, {}, {}
    for i, s in pairs:
        meas_psd = metrics.from_db(np.asarray(measured_db[s], float)[i, : f.size])
        measured[i, s] = line_power(f, meas_psd, line_f[i], half)
        base[i, s] = line_power(f, base_psd[i, s], line_f[i], half)
        # the model's misfit of the continuum beside the line (a calibration's shoulder) is not the
        # line: the model's line power is taken at the measured/model level 3-8 bins either side
        side = (np.abs(f - line_f[i]) >= 3 * df) & (np.abs(f - line_f[i]) <= 8 * df)
        level[i, s] = float(np.median(meas_psd[side] / base_psd[i, s][side]))

    def probe(size):
        if spatial:
            spec = (f"{__name__}:TerrainProbe", {"wavelength_m": lam, "amplitude_m": size, "tracks": mask})
            probe_f = lambda i: conditions[i].speed_mps / lam   # noqa: E731
        else:
            spec = (f"{__name__}:ForceProbe", {"frequency_hz": item.frequency_hz, "force_n": size,
                                               "point": FORCE_POINTS.index(force_point)})
            probe_f = lambda i: item.frequency_hz   # noqa: E731
        with_probe = mean_psds([*effects, spec])
        est = {}
        # per signal, the line powers summed over its runs: a run whose noise took the line below the
        # model's own counts against one that lifted it
        for sig in sigs:
            own = [(i, s) for i, s in pairs if s == sig]
            excess = sum(measured[key] - level[key] * base[key] for key in own)
            response = sum(line_power(f, with_probe[key] - base_psd[key], probe_f(key[0]), half) for key in own)
            if excess > 0 and response > 0:
                est[sig] = size * math.sqrt(excess / response)
        return est

    size = probe_amplitude_m if spatial else probe_force_n
    est = probe(size)
    for _ in range(2):
        if est:
            break
        # a probe line much weaker than the model's own is lost in their cross term (common seeds
        # cancel the model's power, not the cross term): ten times the probe
        size *= 10.0
        est = probe(size)
    if refine and est:
        first = float(np.exp(np.mean(np.log(list(est.values())))))
        if not 0.5 <= first / size <= 2.0:
            size = first
            est = probe(size) or est
    if not est:
        raise DrillrigError("estimate_input_size: the probe produced no line where the excess is, or there is no "
                            "excess over the model's own line power")
    # each signal weighs by the runs that show the line in it: one that shows it once sizes it on
    # the others' noise as much as on the line
    logs = np.log(list(est.values()))
    w = np.array([max(1, int(np.isfinite(item.per_signal[sig]["excess_db"]).sum())) for sig in est], dtype=float)
    value = float(np.exp(np.average(logs, weights=w)))
    spread = np.sqrt(np.average((logs - np.log(value)) ** 2, weights=w) * logs.size / max(logs.size - 1, 1))
    factor = float(max(1.1, np.exp(spread)) if logs.size > 1 else 2.0)
    scale, units = (1e3, "mm") if spatial else (1.0, "N")
    per_signal = {s: est.get(s, float("nan")) * scale for s in sigs}
    if spatial:
        plugin = (f"an effect adding {value * scale:.2g} mm · sin(2π x / {item.wavelength_m:.3g} m + φ) to the "
                  f"terrain tracks ({', '.join(tracks)}) with inputs.add_height")
        probe_desc = {"kind": "terrain", "wavelength_m": lam, "amplitude_m": size, "tracks": list(tracks)}
    else:
        plugin = (f"an effect adding {value:.3g} N · sin(2π · {item.frequency_hz:.3g} Hz · t) at {force_point} "
                  f"with inputs.add_external_force")
        probe_desc = {"kind": "force", "frequency_hz": item.frequency_hz, "force_n": size, "point": force_point}
    result = {"quantity": "terrain amplitude" if spatial else "force amplitude", "value": value * scale,
              "units": units, "uncertainty_factor": factor, "where": where, "per_signal": per_signal,
              "probe": probe_desc, "seeds": list(seeds), "plugin": plugin}
    item.input_estimate = result
    return result
