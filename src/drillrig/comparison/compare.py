"""Compare a measured run's spectra with a model ensemble's: numbers, uncertainties, words.

``compare(measured, model)`` takes one measured :class:`Spectrum` (or a run / run-file
path, processed or raw, see below) and a list of model spectra, typically the same
conditions simulated over several terrain seeds, and returns a :class:`Comparison`.

What is computed, per signal (all errors are model − measured, dB):

- measured PSD with its 95 % χ² confidence band (ν from the Welch segment count);
- model median PSD per bin (median of the members' dB levels) with the members'
  10th–90th percentile band (with fewer than about five members that is close to min–max);
- per-band signed error: median over members of the member's band power, against the
  measured band power; its uncertainty combines the measured band's χ² dof (Satterthwaite
  over correlated bins) and the standard error of the ensemble median, in quadrature;
- log-spectral distance over the band of interest (:func:`metrics.log_spectral_distance`)
  with its uncertainty and noise floor (:func:`metrics.lsd_uncertainty`); the per-bin dB
  noise is ``σ_k² = σ_measured² + σ_model,k²`` where ``σ_measured = db_std(ν)`` and
  ``σ_model,k`` is the ensemble median's standard error at bin ``k`` (with one member, that
  member's own χ² value);
- variance ratio: power over the whole frequency axis (Parseval: the variance of the
  mean-removed processed signal), same uncertainty rule as a band;
- peaks: prominent maxima (``find_peaks``) on each side inside the band of interest,
  matched one-to-one within a frequency tolerance; a prominent peak left over is matched
  with a weaker local maximum on the other side before it is declared unmatched, so a
  detection threshold alone does not make a peak "missing".

Inputs: a processed run (its ``/analysis/psd``), a raw run (processed in memory by the same
pipeline as ``drillrig process``; the file is not written unless ``write_processed``), a
:class:`Spectrum`, or a :class:`LoadedSpectrum`.  Signals: by default those both sides have and,
when a side is simulated, only those the model produces: a simulated signal whose spectrum is
white over the band of interest (spectral flatness, :func:`metrics.spectral_flatness`, of at
least ``white_flatness`` of what white noise gives at the member's dof,
:func:`metrics.white_noise_flatness`, in every simulated member) is the simulator's sensor noise and nothing
else — the 2-D model has no boom pitch, roll or yaw (``boom_accel_x/y``, the gyros) and holds the
frame and return pressures constant, and the row-unit pressure too unless an effect makes it
move; ``signals="all"`` compares every common signal.  Conditions: when the
speed, pressure or depth of a model run differs from the measured run's (beyond
``speed_tolerance``, ``pressure_tolerance`` relative, ``depth_tolerance_mm``; the model's speed
is expected at ``speed_factor`` × the measured one, the ground-speed factor) the comparison says
so in :attr:`Comparison.warnings` and warns (:class:`ConditionsWarning`).

A band is a *finding* if its error exceeds both ``threshold_db`` and ``z`` times the
combined uncertainty, where ``run_to_run_db`` (the ±0.58 dB the thesis measured between
repeated baseline runs, §4.2.5) is added in quadrature: a model cannot be asked to be
closer to one run than runs are to each other.  Adjacent flagged bands of the same sign
merge into one clause whose error is recomputed over the merged span.
"""
from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from drillrig.comparison import metrics, words
from drillrig.comparison.result import Result, plain
from drillrig.comparison.settings import AnalysisSettings
from drillrig.processing.provenance import left_out
from drillrig.processing.results import Spectrum
from drillrig.runfile import NO_ANALYSIS_ADVICE, Run, open_run
from drillrig.utils.errors import DrillrigError, RunFileError
from drillrig.utils.validate import as_names

JSON_SCHEMA = "drillrig.comparison"
JSON_VERSION = 1

# /meta key, word, units of the conditions both sides must share
CONDITIONS = (("speed_mps", "speed", "m/s"), ("hydraulic_pressure_kpa", "pressure", "kPa"), ("depth_mm", "depth", "mm"))


class ConditionsWarning(UserWarning):
    """The model runs were made at other conditions (speed, pressure, depth) than the measured run."""


@dataclass(frozen=True)
class Settings(AnalysisSettings):
    """The knobs of a comparison (all recorded in its JSON); ``band_of_interest_hz`` and
    ``run_to_run_db`` are the :class:`~.settings.AnalysisSettings` diagnose shares.

    Parameters
    ----------
    band_of_interest_hz : (float, float)
        The frequency band compared (Hz).
    run_to_run_db : float
        Variability between repeated runs of one condition (dB), part of every band's tolerance.
    bands_hz : tuple of (float, float)
        Explicit bands (Hz); empty: 1 Hz bands over the band of interest.
    threshold_db : float
        A band is a finding if its error exceeds this (dB) …
    z : float
        … and ``z`` times its combined uncertainty.
    confidence : float
        Confidence level of the measured variance's interval.
    ensemble_percentiles : (float, float)
        The model ensemble's band drawn in the overlays (percent).
    prominence_db : float
        A PSD peak stands out at least this much (dB) …
    prominence_sigmas : float
        … or this many standard deviations of the estimate, whichever is more.
    counterpart_prominence_db : float
        A weaker peak that counts as the other side's counterpart (dB).
    tolerance_hz : float
        Peaks match within this (Hz) …
    tolerance_rel : float
        … or this fraction of their frequency, whichever is more.
    speed_tolerance : float
        Relative speed difference of the two sides that is warned about.
    pressure_tolerance : float
        Relative pressure difference that is warned about.
    depth_tolerance_mm : float
        Depth difference that is warned about (mm).
    speed_factor : float
        The model runs at this factor × the measured speed (the ground-speed factor).
    white_flatness : float
        A simulated signal whose spectral flatness is at least this share of white noise's at the
        member's dof in every member is sensor noise only and left out.
    """

    bands_hz: tuple[tuple[float, float], ...] = ()
    threshold_db: float = 3.0
    z: float = 2.0
    confidence: float = 0.95
    ensemble_percentiles: tuple[float, float] = (10.0, 90.0)
    prominence_db: float = 3.0
    prominence_sigmas: float = 5.0
    counterpart_prominence_db: float = 1.0
    tolerance_hz: float = 0.5
    tolerance_rel: float = 0.1
    speed_tolerance: float = 0.03
    pressure_tolerance: float = 0.05
    depth_tolerance_mm: float = 2.0
    speed_factor: float = 1.0
    white_flatness: float = 0.8


@dataclass(frozen=True)
class SignalCurves:
    """What a PSD overlay draws for one signal (dB re 1 unit²/Hz)."""

    units: str
    measured_db: np.ndarray
    measured_ci_low_db: np.ndarray
    measured_ci_high_db: np.ndarray
    model_median_db: np.ndarray
    model_low_db: np.ndarray
    model_high_db: np.ndarray


@dataclass(frozen=True)
class LoadedSpectrum:
    """A spectrum with what a comparison needs to know of its run.

    ``source``: the run file's source (``acquired``, ``simulated``, ``imported``; "" for a bare
    spectrum); ``window_s``: the steady window the spectrum covers (s); ``processed_in_memory``:
    the run was raw and was processed for this comparison without writing into it; ``left_out``: the
    signals its processing left out, with why (a dead channel, or a step that needs one)."""

    spectrum: Spectrum
    path: str = ""
    meta: dict = field(default_factory=dict)
    source: str = ""
    window_s: tuple[float, float] | None = None
    processed_in_memory: bool = False
    left_out: dict[str, str] = field(default_factory=dict)     # signal -> why processing left it out (a dead channel)

    @property
    def duration_s(self) -> float | None:
        return None if self.window_s is None else self.window_s[1] - self.window_s[0]


SpectrumSource = Spectrum | LoadedSpectrum | Run | str | os.PathLike


def load_spectrum(x: SpectrumSource, *, write_processed: bool = False) -> LoadedSpectrum:
    """The spectrum of a run file, a :class:`Run` or a :class:`Spectrum`, with its run's metadata.

    A processed run gives its ``/analysis/psd``; a raw run is processed by the pipeline of
    ``drillrig process`` — in memory, leaving the file as it was, unless ``write_processed``
    (then ``/processed`` and ``/analysis`` are written beside ``/raw``, which is never modified)."""
    if isinstance(x, LoadedSpectrum):
        return x
    if isinstance(x, Spectrum):
        return LoadedSpectrum(x)
    run = x if isinstance(x, Run) else open_run(x)
    if "psd" in run.analysis_kinds:
        processed = run.processed
        window = (processed.t_start, processed.t_end) if processed is not None else None
        return LoadedSpectrum(Spectrum.from_run(run), str(run.path), dict(run.meta), run.source, window,
                              left_out=left_out(run.provenance)[0])
    if not run.raw_channels:
        if run.simulated_without_analysis:
            raise RunFileError(f"{run.path}: nothing to compare: {NO_ANALYSIS_ADVICE}")
        raise RunFileError(f"{run.path}: neither /analysis/psd nor /raw channels: nothing to compare")
    from drillrig.processing.pipeline import process_in_memory

    res = process_in_memory(run.path, "compare", write=write_processed)
    return LoadedSpectrum(res.spectrum, str(run.path), dict(run.meta), run.source, tuple(res.window_s),
                          processed_in_memory=not write_processed, left_out=left_out(res.provenance)[0])


def _common_axis(sources: list[LoadedSpectrum]) -> np.ndarray:
    """The shared frequency axis; spectra of different sample rates are cut to the common range."""
    axes = [s.spectrum.frequency_hz for s in sources]
    n = min(a.size for a in axes)
    ref = axes[0][:n]

    def named(x: LoadedSpectrum) -> str:      # the file first: copies of one run share its run id
        return x.path or repr(x.spectrum.run_id)

    for s, a in zip(sources, axes):
        if not np.allclose(a[:n], ref, rtol=1e-9, atol=1e-9):
            raise DrillrigError(
                f"{named(s)}: its spectrum is on another frequency axis "
                f"(resolution {s.spectrum.resolution_hz} Hz, {a.size} bins) than {named(sources[0])} "
                f"({sources[0].spectrum.resolution_hz} Hz, {axes[0].size} bins); "
                f"process both with the same --resolution")
    return ref


def _check_bands(opts: Settings, top_hz: float) -> None:
    """The band of interest and the error bands lie on the spectra's axis (0 to ``top_hz``, Nyquist)."""
    for what, (lo, hi), fix in [("band of interest", opts.band_of_interest_hz, "band_of_interest (--band)"),
                                *(("error band", b, "bands") for b in opts.bands_hz)]:
        if not 0.0 <= lo < hi <= top_hz * (1 + 1e-9):
            raise DrillrigError(f"compare: the {what} {lo:g}–{hi:g} Hz is not within the spectra's axis, 0–{top_hz:g} "
                                f"Hz (up to the Nyquist frequency of the processed rate); choose {fix} inside it")


def chosen_signals(signals) -> list[str] | str | None:
    """The ``signals`` argument of :func:`compare` as it is meant: None (the default choice), ``"all"``
    (also as ``["all"]``), or a list of names (one name alone is a list of one)."""
    names = as_names(signals, "compare: signals", DrillrigError)
    if names is None or names == ["all"]:
        return None if names is None else "all"
    if "all" in names:
        raise DrillrigError(f"--signals: 'all' stands alone (every common signal); got {names}: give 'all' or "
                            f"signal names (signals='all' in Python)")
    return names


def _pick_signals(sources: list[LoadedSpectrum], signals: Sequence[str] | str | None,
                  settings: Settings) -> tuple[list[str], list[str]]:
    """(signals compared, signals both sides have but left out because the model does not produce them)."""
    common = [s for s in sources[0].spectrum.signals if all(s in o.spectrum.psd for o in sources[1:])]
    if signals is None or signals == "all":
        if not common:
            raise DrillrigError(f"no signal is in both the measured and every model spectrum; measured has "
                                f"{sources[0].spectrum.signals}, model {sources[1].spectrum.signals}")
        simulated = [s.spectrum for s in sources if s.source == "simulated"]
        if signals is not None or not simulated:
            return common, []
        band = settings.band_of_interest_hz
        # against what white noise gives at the member's dof: a short record's estimate is far from flat
        noise_only = [sig for sig in common if all(
            metrics.spectral_flatness(sp.frequency_hz, sp.psd[sig], band) / metrics.white_noise_flatness(
                _spectrum_dof(sp)) >= settings.white_flatness for sp in simulated)]
        chosen = [sig for sig in common if sig not in noise_only]
        if not chosen:
            raise DrillrigError(f"every signal in both spectra ({common}) is white sensor noise in the model; pass "
                                f"signals='all' (--signals all) to compare them anyway")
        return chosen, noise_only
    missing = [s for s in signals if s not in common]
    if missing:
        why = "".join(f"; {src.spectrum.run_id or src.path} lacks {sig}: its processing left it out "
                      f"({src.left_out[sig]})" for src in sources for sig in missing if sig in src.left_out)
        raise DrillrigError(f"signal(s) {missing} not in every spectrum compared{why}; signals common to all: "
                            f"{common}")
    return list(signals), []


def _side_warnings(sources: list[LoadedSpectrum]) -> list[str]:
    """A simulated run in the measured place with a measured one among the models: the arguments swapped?"""
    measured = [s for s in sources[1:] if s.source in ("acquired", "imported")]
    if sources[0].source != "simulated" or not measured:
        return []
    return [f"the run compared ({sources[0].spectrum.run_id or sources[0].path}) is simulated and "
            f"{', '.join(s.spectrum.run_id or s.path for s in measured)} on the model side is measured: the "
            f"measured run goes first (compare MEASURED MODEL …)"]


def _absent_warnings(sources: list[LoadedSpectrum]) -> list[str]:
    """Signals every model run has and the measured run lacks (a channel not recorded, or left out by its
    processing: a dead channel): said, with why where the run records it, not dropped silently."""
    measured = sources[0].spectrum
    name = measured.run_id or sources[0].path
    absent = [s for s in sources[1].spectrum.signals
              if s not in measured.psd and all(s in o.spectrum.psd for o in sources[1:])]
    why = sources[0].left_out
    by_reason: dict[str, list[str]] = {}
    for s in absent:
        if s in why:
            by_reason.setdefault(why[s], []).append(s)
    unknown = [s for s in absent if s not in why]
    return ([f"{', '.join(signals)} {'is' if len(signals) == 1 else 'are'} in the model runs but "
             f"{'was' if len(signals) == 1 else 'were'} left out of the measured run {name} by its processing "
             f"({reason}): not compared" for reason, signals in by_reason.items()]
            + ([f"{', '.join(unknown)} {'is' if len(unknown) == 1 else 'are'} in the model runs but not in the "
                f"measured run {name}: not compared (was the channel recorded?)"] if unknown else []))


def condition_warnings(measured: LoadedSpectrum, models: Sequence[LoadedSpectrum], settings: Settings) -> list[str]:
    """One sentence per condition (speed, pressure, depth) on which model runs differ from the measured run."""
    out = []
    tolerance = {"speed_mps": lambda ref: settings.speed_tolerance * abs(ref),
                 "hydraulic_pressure_kpa": lambda ref: settings.pressure_tolerance * abs(ref),
                 "depth_mm": lambda ref: settings.depth_tolerance_mm}
    for key, word, units in CONDITIONS:
        if key not in measured.meta:
            continue
        ref = float(measured.meta[key]) * (settings.speed_factor if key == "speed_mps" else 1.0)
        off = [(m.spectrum.run_id or m.path, float(m.meta[key])) for m in models
               if key in m.meta and abs(float(m.meta[key]) - ref) > tolerance[key](ref)]
        if off:
            values = sorted({v for _, v in off})
            expected = f"{ref:g} {units}"
            if key == "speed_mps" and settings.speed_factor != 1.0:
                expected += f" ({settings.speed_factor:g} × the measured {float(measured.meta[key]):g})"
            out.append(f"{word} differs: {len(off)} of {len(models)} model run(s) at "
                       f"{', '.join(f'{v:g}' for v in values)} {units}, the measured run "
                       f"{measured.spectrum.run_id or measured.path!r} at {expected}; the comparison mixes conditions "
                       f"(`drillrig compare RUN --sim` simulates the run's own)")
    return out


def _check_units(sig: str, sources: list[LoadedSpectrum]) -> str:
    units = {s.spectrum.units.get(sig, "") for s in sources} - {""}
    if len(units) > 1:
        raise DrillrigError(f"signal {sig!r} has different units in the spectra compared: {sorted(units)}")
    return units.pop() if units else ""


def _spectrum_dof(s: Spectrum) -> float:
    sample_rate_hz = 2.0 * float(s.frequency_hz[-1])  # one-sided axis up to Nyquist (even segment length)
    return metrics.welch_dof(s.n_segments, sample_rate_hz, s.resolution_hz, s.overlap, s.window)


class _SignalData:
    """One signal's measured PSD and model member PSDs on a common axis, with their statistics."""

    def __init__(self, f, p_meas, p_members, dof_meas, dof_members, r, settings: Settings):
        self.f, self.p_meas, self.p_members = f, p_meas, p_members
        self.dof_meas, self.dof_members, self.r, self.settings = dof_meas, dof_members, r, settings
        self.sigma_meas_db = float(metrics.db_std(dof_meas))
        levels = metrics.to_db(p_members)
        self.model_db, self.model_low_db, self.model_high_db, se = metrics.ensemble_stats_db(
            levels, settings.ensemble_percentiles)
        self.sigma_model_db = se if p_members.shape[0] > 1 else np.full(f.shape, metrics.db_std(dof_members[0]))

    def band_errors(self, bands) -> tuple[np.ndarray, np.ndarray]:
        """Signed error (dB) and its standard uncertainty per band."""
        meas = metrics.to_db(metrics.band_power(self.f, self.p_meas, bands))
        sigma_meas = metrics.db_std(metrics.band_dof(self.f, self.p_meas, bands, self.dof_meas, self.r))
        member = metrics.to_db(metrics.band_power(self.f, self.p_members, bands))
        med, _, _, se = metrics.ensemble_stats_db(member)
        if self.p_members.shape[0] == 1:
            se = metrics.db_std(metrics.band_dof(self.f, self.p_members[0], bands, self.dof_members[0], self.r))
        return med - meas, np.sqrt(sigma_meas**2 + se**2)

    def lsd(self, band) -> tuple[float, float, float]:
        m = metrics.band_masks(self.f, [band])[0]
        lsd = metrics.log_spectral_distance(self.f, metrics.from_db(self.model_db), self.p_meas, band)
        diff = self.model_db[m] - metrics.to_db(self.p_meas[m])
        sigma = np.sqrt(self.sigma_meas_db**2 + self.sigma_model_db[m] ** 2)
        unc, floor = metrics.lsd_uncertainty(diff, sigma, self.r)
        return lsd, unc, floor

    def significant(self, err_db, unc_db, extra_var_db2=0.0) -> np.ndarray:
        s = self.settings
        tol = s.z * np.sqrt(np.nan_to_num(np.asarray(unc_db) ** 2) + extra_var_db2 + s.run_to_run_db**2)
        err = np.asarray(err_db)
        return (np.abs(err) > s.threshold_db) & (np.abs(err) > tol)

    def peaks(self) -> tuple[list[dict], list[str], list[dict]]:
        """Peak rows (for the peaks table), finding clauses and finding details."""
        s, f, boi = self.settings, self.f, self.settings.band_of_interest_hz
        meas_db = metrics.to_db(self.p_meas)
        sig_model = float(np.nanmedian(self.sigma_model_db))
        thr_meas = max(s.prominence_db, s.prominence_sigmas * self.sigma_meas_db) if np.isfinite(
            self.sigma_meas_db) else s.prominence_db
        thr_model = max(s.prominence_db, s.prominence_sigmas * sig_model) if np.isfinite(sig_model) else s.prominence_db
        strong_m = metrics.find_psd_peaks(f, meas_db, thr_meas, boi)
        strong_s = metrics.find_psd_peaks(f, self.model_db, thr_model, boi)
        weak_m = metrics.find_psd_peaks(f, meas_db, s.counterpart_prominence_db, boi)
        weak_s = metrics.find_psd_peaks(f, self.model_db, s.counterpart_prominence_db, boi)

        def tol(fa):
            return np.maximum(s.tolerance_hz, s.tolerance_rel * f[fa])

        pairs = [(strong_m[i], strong_s[j]) for i, j in metrics.match_peaks(f[strong_m], f[strong_s],
                                                                            tol(strong_m))[0]]
        used_m, used_s = {a for a, _ in pairs}, {b for _, b in pairs}
        left_m = np.array([k for k in strong_m if k not in used_m], dtype=int)
        cand_s = np.array([k for k in weak_s if k not in used_s], dtype=int)
        p2, un_m, _ = metrics.match_peaks(f[left_m], f[cand_s], tol(left_m))
        pairs += [(left_m[i], cand_s[j]) for i, j in p2]
        used_m, used_s = {a for a, _ in pairs}, {b for _, b in pairs}
        left_s = np.array([k for k in strong_s if k not in used_s], dtype=int)
        cand_m = np.array([k for k in weak_m if k not in used_m], dtype=int)
        p3, un_s, _ = metrics.match_peaks(f[left_s], f[cand_m], tol(left_s))
        pairs += [(cand_m[j], left_s[i]) for i, j in p3]
        pairs.sort()
        amp_var = np.nan_to_num(self.sigma_meas_db**2 + sig_model**2)
        # a leftover peak counts as missing on the other side only if that side is significantly lower there
        lonely_m = sorted(int(k) for k in left_m[un_m] if self.significant(meas_db[k] - self.model_db[k], 0.0,
                                                                           amp_var))
        lonely_s = sorted(int(k) for k in left_s[un_s] if self.significant(self.model_db[k] - meas_db[k], 0.0,
                                                                           amp_var))

        rows, clauses, details = [], [], []
        df = float(f[1] - f[0])
        widths = dict(zip(strong_m, metrics.peak_widths_hz(f, meas_db, strong_m)))
        for a, b in pairs:
            amp = float(self.model_db[b] - meas_db[a])
            rows.append({"kind": "matched", "f_measured_hz": float(f[a]), "f_model_hz": float(f[b]),
                         "frequency_error_hz": float(f[b] - f[a]), "measured_db": float(meas_db[a]),
                         "model_db": float(self.model_db[b]), "amplitude_error_db": amp})
            # a shift within the measured peak's upper half is not a different frequency
            moved = abs(f[b] - f[a]) > max(2 * df, widths.get(a, 0.0) / 2) + 1e-9
            off = bool(self.significant(amp, 0.0, amp_var))
            if moved or off:
                clauses.append(words.peak_mismatch_clause(float(f[a]), float(f[b]) if moved else float(f[a]),
                                                          amp if off else None))
                details.append({"kind": "peak_mismatch", "f_measured_hz": float(f[a]), "f_model_hz": float(f[b]),
                                "amplitude_error_db": amp})
        for a in lonely_m:
            rows.append({"kind": "measured_only", "f_measured_hz": float(f[a]), "measured_db": float(meas_db[a])})
            clauses.append(words.unmatched_measured_clause(float(f[a])))
            details.append({"kind": "peak_unmatched_measured", "f_measured_hz": float(f[a])})
        for b in lonely_s:
            rows.append({"kind": "model_only", "f_model_hz": float(f[b]), "model_db": float(self.model_db[b])})
            clauses.append(words.unmatched_model_clause(float(f[b])))
            details.append({"kind": "peak_unmatched_model", "f_model_hz": float(f[b])})
        return rows, clauses, details

    def curves(self, units: str) -> SignalCurves:
        lo, hi = metrics.chi2_interval(self.p_meas, self.dof_meas, self.settings.confidence) if np.isfinite(
            self.dof_meas) else (self.p_meas, self.p_meas)
        return SignalCurves(units, metrics.to_db(self.p_meas), metrics.to_db(lo), metrics.to_db(hi),
                            self.model_db, self.model_low_db, self.model_high_db)


def _band_label(b: tuple[float, float]) -> str:
    return f"{words.hz(b[0])}–{words.hz(b[1])}"


def compare(measured: SpectrumSource, model: Sequence[SpectrumSource] | SpectrumSource,
            signals: Sequence[str] | str | None = None, bands: float | Sequence[tuple[float, float]] = 1.0,
            band_of_interest: tuple[float, float] = (0.5, 15.0), *, write_processed: bool = False,
            **settings) -> Comparison:
    """Compare ``measured`` with the ``model`` ensemble; see the module docstring for the statistics.

    ``measured`` and ``model`` items: run files (processed, or raw: processed in memory unless
    ``write_processed``), :class:`Run`, :class:`Spectrum` or :class:`LoadedSpectrum`.
    ``signals``: names, ``"all"``, or None (the signals the model produces when a side is simulated).
    ``bands`` is a band width in Hz (contiguous bands over ``band_of_interest`` with
    whole-multiple edges, :func:`metrics.band_edges`) or explicit ``(lo_hz, hi_hz)`` pairs.
    Further keyword arguments set fields of :class:`Settings` (``threshold_db``, ``z``,
    ``run_to_run_db``, ``tolerance_hz``, ``speed_factor`` …).

    Parameters
    ----------
    measured : str, os.PathLike, Run, Spectrum or LoadedSpectrum
        The measured run.
    model : one of those, or a sequence of them
        The model ensemble (e.g. simulations of the measured conditions over several seeds).
    signals : sequence of str, "all" or None
        The signals compared; None: those the model produces when a side is simulated.
    bands : float or sequence of (float, float)
        A band width (Hz) or explicit ``(lo_hz, hi_hz)`` bands.
    band_of_interest : (float, float)
        The frequency range judged (Hz).
    write_processed : bool
        Write ``/processed`` and ``/analysis`` into a raw run file given as ``measured`` or ``model``.
    **settings
        Fields of :class:`Settings`.

    Returns
    -------
    Comparison
        Per-signal log-spectral distance (dB) with its uncertainty, per-band errors (dB), peak
        matches (Hz), the findings as sentences, warnings; ``table()``, ``to_json()``, ``report()``.
    """
    models = [model] if isinstance(model, (Spectrum, LoadedSpectrum, Run, str, os.PathLike)) else list(model)
    if not models:
        raise DrillrigError("compare needs at least one model spectrum")
    band_list = (metrics.band_edges(band_of_interest, float(bands)) if np.isscalar(bands)
                 else [tuple(map(float, b)) for b in bands])
    try:
        opts = Settings(band_of_interest_hz=tuple(map(float, band_of_interest)), bands_hz=tuple(band_list), **settings)
    except TypeError as e:
        raise DrillrigError(f"compare: {e}; known settings: {list(Settings.__dataclass_fields__)}") from None

    sources = [load_spectrum(x, write_processed=write_processed) for x in [measured, *models]]
    f = _common_axis(sources)
    _check_bands(opts, float(f[-1]))
    names, left_out = _pick_signals(sources, chosen_signals(signals), opts)
    notes = _side_warnings(sources) + _absent_warnings(sources) + condition_warnings(sources[0], sources[1:], opts)
    for text in notes:
        warnings.warn(text, ConditionsWarning, stacklevel=2)
    meas = sources[0].spectrum
    r = metrics.bin_correlation(meas.resolution_hz, float(f[1] - f[0]), meas.window)
    dof_meas = _spectrum_dof(meas)
    dof_members = [_spectrum_dof(s.spectrum) for s in sources[1:]]
    all_band = [(-np.inf, np.inf)]  # Parseval: the variance of the mean-removed signal

    per_signal, band_err, band_unc, peak_rows, findings, details, curves = [], {}, {}, [], [], [], {}
    for sig in names:
        units = _check_units(sig, sources)
        d = _SignalData(f, meas.psd[sig][: f.size], np.array([s.spectrum.psd[sig][: f.size] for s in sources[1:]]),
                        dof_meas, dof_members, r, opts)
        curves[sig] = d.curves(units)
        err, unc = d.band_errors(band_list)
        band_err[sig], band_unc[sig] = err, unc
        (boi_err,), (boi_unc,) = d.band_errors([opts.band_of_interest_hz])
        (var_err,), (var_unc,) = d.band_errors(all_band)
        lsd, lsd_unc, floor = d.lsd(opts.band_of_interest_hz)

        clauses = []
        flags = np.where(d.significant(err, unc), np.sign(err), 0).astype(int)
        for i, j, _sign in metrics.merge_runs(flags):
            span = (band_list[i][0], band_list[j - 1][1])
            (e,), _ = d.band_errors([span])
            k = i + int(np.argmax(np.abs(err[i:j])))
            worst = (*band_list[k], float(err[k])) if j - i > 1 else None
            clauses.append(words.band_clause(*span, e, worst))
            details.append({"signal": sig, "kind": "band", "lo_hz": span[0], "hi_hz": span[1], "error_db": float(e),
                            "worst_band_hz": list(band_list[k]), "worst_error_db": float(err[k])})
        if d.significant(var_err, var_unc):
            clauses.append(words.variance_clause(var_err))
            details.append({"signal": sig, "kind": "variance", "error_db": float(var_err)})
        rows, pclauses, pdetails = d.peaks()
        clauses += pclauses
        details += [{"signal": sig, **x} for x in pdetails]
        peak_rows += [{"signal": sig, **x} for x in rows]
        if clauses:
            findings.append(words.sentence(sig, clauses))
        kinds = [x["kind"] for x in rows]
        per_signal.append({"signal": sig, "units": units, "lsd_db": lsd, "lsd_uncertainty_db": lsd_unc,
                           "lsd_noise_floor_db": floor, "band_error_db": float(boi_err),
                           "band_error_uncertainty_db": float(boi_unc), "variance_ratio_db": float(var_err),
                           "variance_ratio_uncertainty_db": float(var_unc), "measured_dof": dof_meas,
                           "peaks_matched": kinds.count("matched"), "peaks_measured_only": kinds.count("measured_only"),
                           "peaks_model_only": kinds.count("model_only")})

    labels = [_band_label(b) for b in band_list]
    return Comparison(
        measured={"run_id": meas.run_id, "path": sources[0].path, "meta": plain(sources[0].meta),
                  "source": sources[0].source, "processed_in_memory": sources[0].processed_in_memory},
        model=[{"run_id": s.spectrum.run_id, "path": s.path, "source": s.source,
                "conditions": {k: s.meta[k] for k, _, _ in CONDITIONS if k in s.meta}} for s in sources[1:]],
        settings=opts, frequency_hz=f,
        per_signal=pd.DataFrame(per_signal).set_index("signal"),
        per_band=pd.DataFrame(band_err, index=labels).T.rename_axis(index="signal", columns="band_hz"),
        per_band_uncertainty=pd.DataFrame(band_unc, index=labels).T.rename_axis(index="signal", columns="band_hz"),
        peaks=pd.DataFrame(peak_rows, columns=_PEAK_COLUMNS),
        findings=findings, findings_detail=details, curves=curves, warnings=notes, signals_left_out=left_out)


_PEAK_COLUMNS = ["signal", "kind", "f_measured_hz", "f_model_hz", "frequency_error_hz", "measured_db", "model_db",
                 "amplitude_error_db"]


def _nan(x):
    return np.nan if x is None else x


@dataclass
class Comparison(Result):
    """The result of :func:`compare`.

    ``per_signal`` (DataFrame, index signal): LSD ± uncertainty and noise floor, error over
    the band of interest ± uncertainty, variance ratio ± uncertainty, peak counts.
    ``per_band`` / ``per_band_uncertainty`` (DataFrame signal × band, dB).
    ``peaks`` (DataFrame: signal, kind ∈ matched/measured_only/model_only, frequencies,
    levels, errors).  ``findings``: one sentence per signal where the model fails;
    ``findings_detail``: the same as records.  ``curves[signal]``: what the overlays draw.
    ``warnings``: conditions on which the two sides differ; ``signals_left_out``: signals both
    sides have that were not compared because the model does not produce them.
    """

    measured: dict
    model: list[dict]
    settings: Settings
    frequency_hz: np.ndarray
    per_signal: pd.DataFrame
    per_band: pd.DataFrame
    per_band_uncertainty: pd.DataFrame
    peaks: pd.DataFrame
    findings: list[str]
    findings_detail: list[dict]
    curves: dict[str, SignalCurves]
    warnings: list[str] = field(default_factory=list)
    signals_left_out: list[str] = field(default_factory=list)

    @property
    def signals(self) -> list[str]:
        return list(self.per_signal.index)

    # ---------------------------------------------------------------- JSON
    def to_json(self) -> dict:
        """Everything as plain JSON types (NaN → null); :meth:`from_json` reads it back."""
        peaks = {}
        for sig in self.signals:
            p = self.peaks[self.peaks["signal"] == sig]
            peaks[sig] = {k: [{c: v for c, v in row.items() if c not in ("signal", "kind") and pd.notna(v)}
                              for row in p[p["kind"] == k].to_dict("records")]
                          for k in ("matched", "measured_only", "model_only")}
        return plain({
            "schema": JSON_SCHEMA, "version": JSON_VERSION,
            "measured": self.measured, "model": self.model,
            "settings": self.settings.__dict__,
            "bands_hz": self.settings.bands_hz,
            "per_signal": self.per_signal.to_dict("index"),
            "per_band": {sig: {"error_db": self.per_band.loc[sig].to_numpy(),
                               "uncertainty_db": self.per_band_uncertainty.loc[sig].to_numpy()}
                         for sig in self.signals},
            "peaks": peaks,
            "findings": self.findings,
            "findings_detail": self.findings_detail,
            "warnings": self.warnings,
            "signals_left_out": self.signals_left_out,
            "spectra": {"frequency_hz": self.frequency_hz,
                        "signals": {sig: c.__dict__ for sig, c in self.curves.items()}},
        })

    @classmethod
    def from_json(cls, d: dict) -> Comparison:
        if d.get("schema") != JSON_SCHEMA:
            raise DrillrigError(f"not a drillrig comparison (schema {d.get('schema')!r}, expected {JSON_SCHEMA!r})")
        s = dict(d["settings"])
        s["band_of_interest_hz"] = tuple(s["band_of_interest_hz"])
        s["bands_hz"] = tuple(tuple(b) for b in s["bands_hz"])
        s["ensemble_percentiles"] = tuple(s["ensemble_percentiles"])
        opts = Settings(**s)
        labels = [_band_label(b) for b in opts.bands_hz]
        sigs = list(d["per_signal"])
        arr = {k: pd.DataFrame({sig: np.array([_nan(v) for v in d["per_band"][sig][k]], dtype=float) for sig in sigs},
                               index=labels).T.rename_axis(index="signal", columns="band_hz")
               for k in ("error_db", "uncertainty_db")}
        rows = [{"signal": sig, "kind": k, **r} for sig in sigs for k, lst in d["peaks"][sig].items() for r in lst]
        per_signal = pd.DataFrame.from_dict(
            {sig: {k: _nan(v) for k, v in row.items()} for sig, row in d["per_signal"].items()}, orient="index")
        curves = {sig: SignalCurves(c["units"], *(np.array([_nan(v) for v in c[k]], dtype=float)
                                                  for k in list(SignalCurves.__dataclass_fields__)[1:]))
                  for sig, c in d["spectra"]["signals"].items()}
        return cls(measured=d["measured"], model=d["model"], settings=opts,
                   frequency_hz=np.asarray(d["spectra"]["frequency_hz"], dtype=float),
                   per_signal=per_signal.rename_axis("signal"), per_band=arr["error_db"],
                   per_band_uncertainty=arr["uncertainty_db"], peaks=pd.DataFrame(rows, columns=_PEAK_COLUMNS),
                   findings=list(d["findings"]), findings_detail=list(d["findings_detail"]), curves=curves,
                   warnings=list(d.get("warnings", [])), signals_left_out=list(d.get("signals_left_out", [])))

    @classmethod
    def read_json(cls, path: str | os.PathLike) -> Comparison:
        return cls.from_json(json.loads(Path(path).read_text()))

    # ---------------------------------------------------------------- text
    def summary_frame(self) -> pd.DataFrame:
        """The per-signal table a person reads: values with their uncertainties as text."""
        p = self.per_signal

        def pm(v, u):
            return [f"{a:+.1f} ± {b:.1f}" if np.isfinite(b) else f"{a:+.1f}" for a, b in zip(p[v], p[u])]

        return pd.DataFrame({
            "LSD dB": [f"{a:.1f} ± {b:.1f}" if np.isfinite(b) else f"{a:.1f}"
                       for a, b in zip(p["lsd_db"], p["lsd_uncertainty_db"])],
            "floor dB": [f"{a:.1f}" for a in p["lsd_noise_floor_db"]],
            "band err dB": pm("band_error_db", "band_error_uncertainty_db"),
            "var ratio dB": pm("variance_ratio_db", "variance_ratio_uncertainty_db"),
            "peaks m/meas/model": [f"{a}/{b}/{c}" for a, b, c in
                                   zip(p["peaks_matched"], p["peaks_measured_only"], p["peaks_model_only"])],
        }, index=p.index)

    def table(self) -> str:
        """Terminal table: per-signal summary, per-band signed errors, peaks, findings."""
        lo, hi = self.settings.band_of_interest_hz
        ids = ", ".join(m["run_id"] or "?" for m in self.model)
        out = [f"measured {self.measured['run_id']!r} vs model ensemble of {len(self.model)} ({ids}); "
               f"errors are model − measured over {words.hz(lo)}–{words.hz(hi)} Hz"]
        if self.measured.get("processed_in_memory"):
            out.append("(the measured run is raw: processed in memory, the file left as it was)")
        out += [f"WARNING: {w}" for w in self.warnings]
        if self.signals_left_out:
            out.append(f"not compared (the model does not produce them; --signals all compares them): "
                       f"{', '.join(self.signals_left_out)}")
        out += ["", self.summary_frame().to_string(), "",
               "per-band error, dB (model − measured):",
               self.per_band.to_string(float_format=lambda v: f"{v:+.1f}")]
        if len(self.peaks):
            out += ["", "peaks:", self.peaks.to_string(index=False, na_rep="", float_format=lambda v: f"{v:.2f}")]
        out += ["", "where the model fails:"] + ([f"  {s}" for s in self.findings] or ["  nothing beyond the "
                                                                                     "uncertainty and threshold"])
        return "\n".join(out)

    # ---------------------------------------------------------------- output
    def write_figures(self, directory: str | os.PathLike) -> list[Path]:
        from drillrig.comparison.report import write_figures

        return write_figures(self, directory)

    def write_report(self, directory: str | os.PathLike) -> Path:
        from drillrig.comparison.report import write_report

        return write_report(self, directory)
