"""The actual ground speed: the ratio of true to set speed from lines whose length is known (issue 9 §5).

The tractor's displayed (set) speed and the drill's true ground speed differ by wheel slip and
display error.  A spatial input of known length ``L`` (the old furrows crossed at an angle,
``s / sin θ`` along travel; the opener-to-packer distance of the feedback, Eq. 3.3; a wheel's
circumference) appears in the spectra at ``f = h · v_true / L`` (h its harmonic), so every such
line in every run measures ``k = v_true / v_set``.

Where a line sits is not only ``v / L``: the machine's response pulls it towards its resonances
(in the baseline model the opener-packer line at 4.4 m/s peaks 13 % below ``v / L``).  With the
model's spectra at the set speeds, each line's reference is therefore the model's own peak near
``h · v / L`` (the same pulling on both sides), and a line the model puts more than
``max_pull`` away from ``h · v / L`` is left out: its place is set by a resonance, not a length.
Without model spectra the reference is ``h · v / L``.

Peak frequency and its precision (:func:`peak_frequency`): a quadratic in dB fitted by
generalised least squares to the bins around the maximum (a Gaussian line is exactly a
parabola in dB; for narrow peaks this is the classic three-point interpolation used by
:func:`drillrig.comparison.peaks_tracking.refine_peak_frequencies`), with the Welch estimate's
per-bin dB scatter (χ²_ν, :func:`drillrig.comparison.metrics.db_std`) and the window's
bin-to-bin correlation (:func:`drillrig.comparison.metrics.bin_correlation`); the vertex's
standard uncertainty follows by the delta method.

Combination: the signals of one run see the same terrain, so their estimates of one line are
not independent — they are averaged with the uncertainty of a typical signal
(:func:`combine_correlated`).  The
(run, line) estimates are then robustly combined: lines more than ``reject_sigma`` standard
deviations from the median are rejected (a spurious peak, a line missed for another),
every line is looked for again near the new estimate, and the factor is the inverse-variance
mean of the rest, its uncertainty the internal one scaled by the Birge ratio when the lines
scatter more than their precision says (line-to-line scatter).

One factor for all runs (:func:`estimate_ground_speed_factor`) assumes every run was driven at
the same fraction of its set speed.  A tractor's slip and its display error change with speed,
load and field (the thesis doubts its 1.1 m/s runs alone, §3.6.1), so
:func:`estimate_ground_speed_factors` estimates one factor per run from that run's own lines;
with ``prior_sd`` each is shrunk towards 1 by a Gaussian prior (the posterior mean and standard
deviation of a normal likelihood and prior), so a run whose lines are weak keeps a factor near 1
and says so in its uncertainty instead of following noise.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy import signal as sps

from drillrig.comparison import metrics
from drillrig.comparison.result import plain
from drillrig.processing.results import Spectrum
from drillrig.utils.errors import DrillrigError

DEFAULT_SIGNALS = ("ru_accel_z", "pw_force", "sf_accel_z", "boom_accel_z")
# the lengths that carry the ground speed by default (keys of drillrig.simulation.parameters.machine_lengths_m)
DEFAULT_LINES = ("furrow_spacing_along_travel", "opener_packer_distance")


@dataclass(frozen=True)
class PeakFrequency:
    """A spectral peak's frequency (Hz) from a quadratic fit in dB, and its standard uncertainty."""

    frequency_hz: float
    uncertainty_hz: float
    level_db: float
    n_bins: int


def peak_frequency(frequency_hz, level_db, index: int, sigma_db, r=None, max_half_width: int = 4,
                   drop_db: float = 3.0, background=None) -> PeakFrequency:
    """Sub-bin frequency of the local maximum at ``index`` of ``level_db`` (dB).

    Fits ``a + b x + c x²`` (x in bins from ``index``) to the bins within ``drop_db`` of the
    maximum (at least one each side, at most ``max_half_width``) by generalised least squares
    with the standard deviation ``sigma_db`` (a number or one per bin) and bin correlation ``r``
    (``r[m]`` between bins ``m`` apart, default uncorrelated); the vertex ``-b / 2c`` and its
    delta-method uncertainty.

    ``background`` (linear power per bin): ``level_db`` is then an *excess* over it and
    ``sigma_db`` the scatter of the measured (excess + background) power, so a bin's excess is
    the noisier the more of the measurement the background is: ``σ_j · (B_j + E_j) / E_j``.  The
    excess ``E_j`` in that weight is the first fit's (unweighted), not the noisy bin itself —
    weights that followed the noisy values would pull the vertex towards the bins that came out
    high.  A fit that does not curve down, or whose vertex leaves the fitted span, falls back to
    the bin frequency with a uniform-within-the-bin uncertainty (``Δf / √12``)."""
    f = np.asarray(frequency_hz, dtype=float)
    y = np.asarray(level_db, dtype=float)
    df = float(f[1] - f[0])
    i = int(index)
    lo = hi = i
    while lo > 0 and i - lo < max_half_width and (y[lo - 1] >= y[i] - drop_db or lo == i):
        lo -= 1
    while hi < y.size - 1 and hi - i < max_half_width and (y[hi + 1] >= y[i] - drop_db or hi == i):
        hi += 1
    fallback = PeakFrequency(float(f[i]), df / np.sqrt(12.0), float(y[i]), 1)
    if i - lo < 1 or hi - i < 1:
        return fallback
    x = np.arange(lo, hi + 1) - i
    X = np.column_stack([np.ones(x.size), x, x**2])
    R = metrics._correlation_matrix(x.size, np.array([1.0]) if r is None else np.asarray(r, dtype=float))
    sd = np.broadcast_to(np.asarray(sigma_db, dtype=float), y.shape)[lo:hi + 1]

    def gls(sd_bins):
        Ci = np.linalg.inv(R * np.outer(sd_bins, sd_bins))
        cov = np.linalg.inv(X.T @ Ci @ X)
        return cov @ X.T @ Ci @ y[lo:hi + 1], cov

    (a, b, c), cov = gls(sd)
    if background is not None:
        excess = metrics.from_db(X @ (a, b, c))
        (a, b, c), cov = gls(sd * (np.asarray(background, dtype=float)[lo:hi + 1] + excess) / excess)
    if not c < 0:
        return fallback
    xv = -b / (2 * c)
    if not (x[0] <= xv <= x[-1]):
        return fallback
    grad = np.array([0.0, -1 / (2 * c), b / (2 * c**2)])
    sd_bins = float(np.sqrt(grad @ cov @ grad))
    return PeakFrequency(float(f[i] + xv * df), sd_bins * df, float(a - b**2 / (4 * c)), int(x.size))


def combine_correlated(values, sigmas) -> tuple[float, float]:
    """Mean of estimates whose errors may be fully correlated (one run's signals see one terrain):
    the inverse-variance mean, with the uncertainty of a typical member, ``sqrt(n / Σ σ⁻²)`` — no
    √n gain — or the members' weighted scatter when that is larger."""
    v, s = np.asarray(values, dtype=float), np.asarray(sigmas, dtype=float)
    w = 1 / s**2
    mean = float(np.sum(w * v) / w.sum())
    return mean, float(max(np.sqrt(v.size / w.sum()), np.sqrt(np.sum(w * (v - mean) ** 2) / w.sum())))


@dataclass(frozen=True)
class LineEstimate:
    """One known-length line in one run: where it was found and the factor it gives."""

    line: str                    # name of the known length
    length_m: float
    harmonic: int
    run_index: int
    speed_mps: float             # set speed of the run
    reference_hz: float          # where the line would be at the set speed (model peak, or h v / L)
    frequency_hz: float          # measured (mean over the signals that show it)
    factor: float
    uncertainty: float
    signals: tuple[str, ...]
    used: bool = True
    note: str = ""

    def to_json(self) -> dict:
        d = asdict(self)
        d["signals"] = list(self.signals)
        return d


@dataclass(frozen=True)
class GroundSpeedFactor:
    """``value`` = true ground speed / set speed, with its standard ``uncertainty``; ``lines``
    are every (run, line) estimate, the ones not used marked with the reason; ``prior_sd``: the
    sd of the Gaussian prior about 1 it was shrunk with (NaN: none)."""

    value: float
    uncertainty: float
    lines: tuple[LineEstimate, ...]
    internal_uncertainty: float = float("nan")
    birge_ratio: float = float("nan")
    prior_sd: float = float("nan")

    def with_prior(self, prior_sd: float) -> GroundSpeedFactor:
        """The posterior with a Gaussian prior N(1, prior_sd²): the inverse-variance mean of this
        estimate and 1 (the prior alone where no line was found)."""
        if not np.isfinite(self.value) or not self.uncertainty > 0:
            return replace(self, value=1.0, uncertainty=float(prior_sd), prior_sd=float(prior_sd))
        w_data, w_prior = self.uncertainty ** -2, float(prior_sd) ** -2
        value = (w_data * self.value + w_prior * 1.0) / (w_data + w_prior)
        return replace(self, value=float(value), uncertainty=float((w_data + w_prior) ** -0.5),
                       prior_sd=float(prior_sd))

    @property
    def n_used(self) -> int:
        return sum(li.used for li in self.lines)

    def differs(self, z: float = 2.0) -> bool:
        """True when the factor differs from 1 by more than ``z`` standard uncertainties."""
        return bool(np.isfinite(self.value) and abs(self.value - 1.0) > z * self.uncertainty)

    def to_json(self) -> dict:
        return plain({"value": self.value, "uncertainty": self.uncertainty,
                      "internal_uncertainty": self.internal_uncertainty, "birge_ratio": self.birge_ratio,
                      "prior_sd": self.prior_sd, "n_used": self.n_used,
                      "lines": [li.to_json() for li in self.lines]})

    def __str__(self) -> str:
        if not np.isfinite(self.value):
            return "ground-speed factor: no known-length line found"
        from drillrig.simulation.parameters import MACHINE_LENGTH_LABELS

        lines = sorted({MACHINE_LENGTH_LABELS.get(li.line, li.line) for li in self.lines if li.used})
        return (f"ground-speed factor {self.value:.3f} ± {self.uncertainty:.3f} (true / set speed) from "
                f"{self.n_used} line(s) over {len({li.run_index for li in self.lines if li.used})} run(s): "
                f"{', '.join(lines)}")


def machine_length_keys(lengths: Mapping[str, float]) -> dict[str, float]:
    """``lengths`` keyed as :func:`~drillrig.simulation.parameters.machine_lengths_m` keys them
    (a report's labels, "furrow spacing along travel", are mapped back to ``furrow_spacing_along_travel``)."""
    from drillrig.simulation.parameters import MACHINE_LENGTH_LABELS

    key_of = {label: key for key, label in MACHINE_LENGTH_LABELS.items()}
    return {key_of.get(name, name): float(v) for name, v in lengths.items()}


def _as_db(spectra, signals, n_bins):
    """Measured spectra → (frequency axis, {signal: (n_runs, n_bins) dB}, per-run σ_dB, resolution, window)."""
    if not spectra:
        raise DrillrigError("estimate_ground_speed_factor: no spectra given")
    s0 = spectra[0]
    f = np.asarray(s0.frequency_hz, dtype=float)[:n_bins]
    levels = {}
    for sig in signals:
        missing = [s.run_id or str(i) for i, s in enumerate(spectra) if sig not in s.psd]
        if missing:
            raise DrillrigError(f"estimate_ground_speed_factor: signal {sig!r} missing from the spectra of "
                                f"{missing}; signals there: {s0.signals}")
        levels[sig] = np.array([metrics.to_db(np.asarray(s.psd[sig])[: f.size]) for s in spectra])
    fs_hz = 2.0 * float(s0.frequency_hz[-1])
    sigma = []
    for s in spectra:
        dof = metrics.welch_dof(s.n_segments, fs_hz, s.resolution_hz, s.overlap, s.window)
        sigma.append(float(metrics.db_std(dof)) if np.isfinite(dof) else 1.0)
    return f, levels, np.array(sigma), float(s0.resolution_hz), str(s0.window)


def _model_levels(model, signals, n_runs, n_bins):
    if model is None:
        return None
    if isinstance(model, Mapping):
        out = {}
        for sig in signals:
            if sig not in model:
                raise DrillrigError(f"estimate_ground_speed_factor: model spectra lack signal {sig!r}; "
                                    f"they have {sorted(model)}")
            a = np.asarray(model[sig], dtype=float)
            if a.shape[0] != n_runs:
                raise DrillrigError(f"estimate_ground_speed_factor: model levels of {sig!r} are for {a.shape[0]} "
                                    f"runs, the measured spectra for {n_runs}")
            out[sig] = a[:, :n_bins]
        return out
    model = list(model)
    if len(model) != n_runs:
        raise DrillrigError(f"estimate_ground_speed_factor: {len(model)} model spectra for {n_runs} runs")
    return {sig: np.array([metrics.to_db(np.asarray(m.psd[sig])[:n_bins]) for m in model]) for sig in signals}


def _best_peak(f, db, lo_hz, hi_hz, prominence_db, near_hz=None):
    """Index of the most prominent local maximum within [lo, hi] (the nearest to ``near_hz`` if given)."""
    idx, props = sps.find_peaks(db, prominence=prominence_db)
    keep = (f[idx] >= lo_hz) & (f[idx] <= hi_hz)
    idx, prom = idx[keep], props["prominences"][keep]
    if idx.size == 0:
        return None
    if near_hz is not None:
        return int(idx[np.argmin(np.abs(f[idx] - near_hz))])
    return int(idx[np.argmax(prom)])


def estimate_ground_speed_factor(speeds_mps: Sequence[float], spectra: Sequence[Spectrum],
                                 known_lengths_m: Mapping[str, float], *, model_spectra=None,
                                 model_sigma_db: float | Sequence[float] | None = None,
                                 lines: Sequence[str] | None = DEFAULT_LINES, harmonics: Sequence[int] = (1,),
                                 signals: Sequence[str] = DEFAULT_SIGNALS,
                                 band_hz: tuple[float, float] = (0.5, 15.0), search: float = 0.15,
                                 max_pull: float = 0.06, prominence_db: float = 2.0, max_level_drop_db: float = 8.0,
                                 reject_sigma: float = 4.0, prior: float = 1.0) -> GroundSpeedFactor:
    """Ground-speed factor ``k = v_true / v_set`` from the known-length lines of runs at several speeds.

    ``speeds_mps``: the set speed of each run (its ``/meta``); ``spectra``: the measured
    :class:`~drillrig.processing.results.Spectrum` of each run; ``known_lengths_m``: name → length
    (m), e.g. ``machine_lengths_m(params)`` (labels as in ``MACHINE_LENGTH_LABELS`` work too);
    ``lines``: which of them to use (None: all).
    ``model_spectra``: the model at the set speeds, one Spectrum per run or ``{signal: (n_runs,
    n_bins) dB}`` on the measured axis (the references then include the machine's pulling, see
    the module docstring); ``model_sigma_db``: the per-bin dB scatter of the model levels (default:
    the measured run's, as for one seed).  A line is looked for within ``±search`` (relative) of
    ``prior ×`` its reference, in ``band_hz``, as a local maximum of at least ``prominence_db``; with
    model spectra, a measured peak more than ``max_level_drop_db`` below the model's line is taken
    for another feature (the line is missing in that run), not for the line.
    """
    v = np.asarray(speeds_mps, dtype=float)
    spectra = list(spectra)
    if v.size != len(spectra):
        raise DrillrigError(f"estimate_ground_speed_factor: {v.size} speeds for {len(spectra)} spectra")
    n_bins = min(np.asarray(s.frequency_hz).size for s in spectra)
    f, meas, sigma, resolution, window = _as_db(spectra, signals, n_bins)
    model = _model_levels(model_spectra, signals, v.size, n_bins)
    r = metrics.bin_correlation(resolution, float(f[1] - f[0]), window)
    sigma_model = (sigma if model_sigma_db is None else np.broadcast_to(np.asarray(model_sigma_db, float), v.shape))
    known_lengths_m = machine_length_keys(known_lengths_m)
    names = list(known_lengths_m) if lines is None else [n for n in lines if n in known_lengths_m]
    if not names:
        raise DrillrigError(f"estimate_ground_speed_factor: none of the lines {list(lines or [])} is among the "
                            f"known lengths {sorted(known_lengths_m)}")

    # references per (run, line): the model's peak near h v / L, or h v / L itself
    refs = []
    for name in names:
        L = float(known_lengths_m[name])
        for h in harmonics:
            for i in range(v.size):
                nominal = h * v[i] / L
                if not (band_hz[0] <= nominal * (1 - search) and nominal * (1 + search) <= band_hz[1]):
                    continue
                if model is None:
                    refs.append((name, L, h, i, nominal, 0.0, {sig: None for sig in signals}, ""))
                    continue
                per_sig, note = {}, ""
                for sig in signals:
                    j = _best_peak(f, model[sig][i], nominal * (1 - max_pull), nominal * (1 + max_pull), prominence_db)
                    if j is not None:
                        pk = peak_frequency(f, model[sig][i], j, sigma_model[i], r)
                        per_sig[sig] = pk
                if not per_sig:
                    note = f"the model has no peak within {max_pull:.0%} of h v / L = {nominal:.2f} Hz"
                refs.append((name, L, h, i, nominal, 0.0, per_sig, note))

    def measure(k_centre: float, window_rel: float) -> list[LineEstimate]:
        out = []
        for name, L, h, i, nominal, _, per_sig, note in refs:
            if note:
                out.append(LineEstimate(name, L, h, i, float(v[i]), nominal, np.nan, np.nan, np.nan, (), False, note))
                continue
            ks, us, fs_, sigs = [], [], [], []
            for sig, ref_pk in per_sig.items():
                ref = nominal if ref_pk is None else ref_pk.frequency_hz
                ref_u = 0.0 if ref_pk is None else ref_pk.uncertainty_hz
                centre = k_centre * ref
                j = _best_peak(f, meas[sig][i], centre * (1 - window_rel), centre * (1 + window_rel),
                               prominence_db)
                if j is None:
                    continue
                pk = peak_frequency(f, meas[sig][i], j, sigma[i], r)
                if ref_pk is not None and pk.level_db < ref_pk.level_db - max_level_drop_db:
                    continue    # far weaker than the model's line: another feature, the line itself is missing
                k = pk.frequency_hz / ref
                u = k * np.hypot(pk.uncertainty_hz / pk.frequency_hz, ref_u / ref)
                ks.append(k), us.append(u), fs_.append(pk.frequency_hz), sigs.append(sig)
            if not ks:
                out.append(LineEstimate(name, L, h, i, float(v[i]), float(np.mean([
                    nominal if p is None else p.frequency_hz for p in per_sig.values()])), np.nan, np.nan, np.nan,
                    (), False, "no measured peak near the reference"))
                continue
            k, u = combine_correlated(ks, us)
            ref_mean = float(np.mean([nominal if p is None else p.frequency_hz
                                      for s, p in per_sig.items() if s in sigs]))
            out.append(LineEstimate(name, L, h, i, float(v[i]), ref_mean, float(np.mean(fs_)), k, u, tuple(sigs)))
        return out

    est = measure(prior, search)
    value, unc, unc_int, birge, est = _robust_combine(est, reject_sigma)
    if np.isfinite(value):
        # look again near the estimate: a line first taken for a neighbour's peak is found now
        typical = np.median([e.uncertainty for e in est if e.used and np.isfinite(e.uncertainty)])
        window_rel = float(np.clip(reject_sigma * max(unc, typical), 0.02, search * 0.99))
        again = measure(value, window_rel)
        value2, unc2, unc_int2, birge2, est2 = _robust_combine(again, reject_sigma)
        if np.isfinite(value2) and sum(e.used for e in est2) >= sum(e.used for e in est):
            value, unc, unc_int, birge, est = value2, unc2, unc_int2, birge2, est2
    return GroundSpeedFactor(value, unc, tuple(est), unc_int, birge)


def estimate_ground_speed_factors(speeds_mps: Sequence[float], spectra: Sequence[Spectrum],
                                  known_lengths_m: Mapping[str, float], *, model_spectra=None,
                                  model_sigma_db: float | Sequence[float] | None = None,
                                  prior_sd: float | None = None, **options) -> list[GroundSpeedFactor]:
    """One ground-speed factor per run, each from that run's own known-length lines.

    The arguments are those of :func:`estimate_ground_speed_factor` (``options``: ``lines``,
    ``harmonics``, ``signals``, ``band_hz``, ``search``, ``max_pull``, …), applied to each run
    alone; ``prior_sd``: shrink each factor towards 1 with a Gaussian prior of that standard
    deviation (:meth:`GroundSpeedFactor.with_prior`), e.g. 0.075 for a set speed believed within
    about 15 % of the true one.  A run's lines carry its run index 0 (each is estimated alone).

    Parameters
    ----------
    speeds_mps : sequence of float
        The set speed of each run (m/s).
    spectra : sequence of Spectrum
        The measured spectrum of each run.
    known_lengths_m : Mapping of str to float
        Name → length (m) of the speed-proportional inputs.
    model_spectra : sequence of Spectrum or Mapping of str to array, optional
        The model at each run's set speed (one Spectrum per run, or ``{signal: (n_runs, n_bins) dB}``).
    model_sigma_db : float or sequence of float, optional
        Per-bin dB scatter of the model levels (one value, or one per run).
    prior_sd : float, optional
        Standard deviation of the Gaussian prior about 1 each factor is shrunk with (None: none).
    **options
        Passed to :func:`estimate_ground_speed_factor`.

    Returns
    -------
    list of GroundSpeedFactor
        One per run, in the runs' order.
    """
    v = list(speeds_mps)
    spectra = list(spectra)
    if len(v) != len(spectra):
        raise DrillrigError(f"estimate_ground_speed_factors: {len(v)} speeds for {len(spectra)} spectra")
    if prior_sd is not None and not prior_sd > 0:
        raise DrillrigError(f"estimate_ground_speed_factors: prior_sd must be > 0, got {prior_sd!r}")
    sigma = None if model_sigma_db is None else np.broadcast_to(np.asarray(model_sigma_db, float), (len(v),))
    out = []
    for i in range(len(v)):
        model = None
        if isinstance(model_spectra, Mapping):
            model = {sig: np.asarray(a)[i:i + 1] for sig, a in model_spectra.items()}
        elif model_spectra is not None:
            model = [list(model_spectra)[i]]
        g = estimate_ground_speed_factor([v[i]], [spectra[i]], known_lengths_m, model_spectra=model,
                                         model_sigma_db=None if sigma is None else float(sigma[i]), **options)
        out.append(g if prior_sd is None else g.with_prior(prior_sd))
    return out


def _robust_combine(est: list[LineEstimate], reject_sigma: float):
    """Inverse-variance mean of the usable estimates after rejecting outliers from the median."""
    ok = [e for e in est if e.used and np.isfinite(e.factor) and e.uncertainty > 0]
    if not ok:
        return np.nan, np.nan, np.nan, np.nan, est
    k = np.array([e.factor for e in ok])
    u = np.array([e.uncertainty for e in ok])
    keep = np.ones(k.size, bool)
    for _ in range(5):
        # the plain median: a single precise outlier must not pull the centre (its weight would)
        centre = float(np.median(k[keep]))
        # normalised residuals; their robust spread widens the cut when the lines scatter beyond their precision
        z = (k - centre) / u
        spread = 1.4826 * np.median(np.abs(z[keep])) if keep.sum() >= 3 else 1.0
        new = np.abs(z) <= reject_sigma * max(1.0, spread)
        if new.sum() == 0 or np.array_equal(new, keep):
            break
        keep = new
    w = 1 / u[keep] ** 2
    value = float(np.sum(w * k[keep]) / w.sum())
    unc_int = float(1 / np.sqrt(w.sum()))
    n = int(keep.sum())
    birge = float(np.sqrt(np.sum(w * (k[keep] - value) ** 2) / (n - 1))) if n > 1 else 1.0
    unc = unc_int * max(1.0, birge)
    rejected = {id(e) for e, kp in zip(ok, keep) if not kp}
    out = [LineEstimate(**{**asdict(e), "used": False,
                           "note": f"rejected: {abs(e.factor - value) / e.uncertainty:.1f} σ from the others"})
           if id(e) in rejected else e for e in est]
    return value, unc, unc_int, birge, out

