"""Pure kernels for following PSD peaks across runs at several speeds (arrays in, arrays out).

A peak whose frequency scales with speed is a spatial input of wavelength ``λ = v / f``
(thesis §4.3.1: residual furrows 0.254 m apart crossed at 45° give λ ≈ 0.36 m, the
opener-to-packer distance λ ≈ 0.66 m); one that stays put is a resonance, described by its
natural frequency and damping ratio.

Damping: the Welch estimate of a lightly damped peak is the true PSD convolved with the
window's spectral kernel, so the half-power bandwidth ``2 ζ f_n`` over-states ζ when the
bandwidth is not many resolution bins wide.  :func:`fit_resonance` therefore fits a
single-degree-of-freedom response *convolved with the Welch window's kernel* to the PSD
around the peak (least squares in dB, ``scipy.optimize.curve_fit``), and reports the
half-power estimate beside it as a cross-check.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal


def sdof_psd(frequency_hz, level, fn_hz, zeta):
    """PSD of a single-degree-of-freedom oscillator driven by white noise, peak ≈ ``level``:
    ``level · (2ζ)² / ((1 − r²)² + (2ζr)²)`` with ``r = f / f_n`` (acceleration-like output
    near the peak; the background is a separate term in :func:`fit_resonance`)."""
    r = np.asarray(frequency_hz, dtype=float) / fn_hz
    return level * (2 * zeta) ** 2 / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


def window_kernel(resolution_hz: float, window: str = "hann", oversample: int = 8, half_width_bins: int = 4):
    """Spectral power kernel of a Welch segment window: ``(offsets_hz, weights)`` summing to 1.

    ``|W(f)|²`` of the window over a segment of ``1/resolution_hz`` s, sampled every
    ``resolution / oversample`` Hz out to ``half_width_bins`` bins; the expected Welch
    estimate is the true PSD convolved with it."""
    n = 256
    w = signal.get_window(window, n, fftbins=True)
    k = np.arange(-half_width_bins * oversample, half_width_bins * oversample + 1) / oversample
    t = np.arange(n)
    W = np.abs(np.exp(-2j * np.pi * np.outer(k, t) / n) @ w) ** 2
    return k * resolution_hz, W / W.sum()


@dataclass(frozen=True)
class Resonance:
    fn_hz: float
    zeta: float
    zeta_half_power: float
    peak_db: float
    fit_ok: bool


def half_power_damping(frequency_hz, psd, index: int) -> float:
    """``ζ ≈ Δf / (2 f_peak)`` with ``Δf`` the full width at half the peak's power (linear PSD)."""
    p = np.asarray(psd, dtype=float)
    df = float(frequency_hz[1] - frequency_hz[0])
    with warnings.catch_warnings():   # an index at a band edge has no prominence: width 0, no warning needed
        warnings.simplefilter("ignore", RuntimeWarning)   # scipy PeakPropertyWarning
        width = signal.peak_widths(p, [index], rel_height=0.5)[0][0] * df
    return float(width / (2 * frequency_hz[index]))


def fit_resonance(frequency_hz, psd, f_peak_hz: float, resolution_hz: float, window: str = "hann",
                  half_span_hz: float | None = None) -> Resonance:
    """Natural frequency and damping ratio of the peak near ``f_peak_hz``.

    Model: ``10·log10(K ∗ sdof_psd(f; level, f_n, ζ) + background)`` fitted over
    ``f_peak ± half_span_hz`` (default: ``max(1 Hz, 0.3 f_peak)``), ``K`` the Welch window's
    kernel (:func:`window_kernel`).  ``fit_ok`` is False when the fit fails or ends at a bound.
    """
    f = np.asarray(frequency_hz, dtype=float)
    p = np.asarray(psd, dtype=float)
    span = half_span_hz or max(1.0, 0.3 * f_peak_hz)
    m = (f >= f_peak_hz - span) & (f <= f_peak_hz + span) & (f > 0)
    fm, pm = f[m], p[m]
    i_peak = int(np.argmin(np.abs(f - f_peak_hz)))
    zeta_hp = half_power_damping(f, p, i_peak)
    off, kern = window_kernel(resolution_hz, window)

    def model_db(x, log_level, fn, zeta, log_bg):
        fine = x[:, None] + off[None, :]
        s = sdof_psd(np.abs(fine), 10.0**log_level, fn, zeta) @ kern
        return 10 * np.log10(s + 10.0**log_bg)

    peak = float(p[i_peak])
    floor = float(np.percentile(pm, 10))
    p0 = (np.log10(peak), f[i_peak], float(np.clip(zeta_hp, 0.01, 0.5)), np.log10(max(floor, peak * 1e-6)))
    lo = (p0[0] - 3, f_peak_hz - span / 2, 0.003, p0[3] - 6)
    hi = (p0[0] + 3, f_peak_hz + span / 2, 0.8, np.log10(peak))
    try:
        (ll, fn, zeta, lb), _ = optimize.curve_fit(model_db, fm, 10 * np.log10(np.maximum(pm, 1e-300)),
                                                   p0=np.clip(p0, lo, hi), bounds=(lo, hi))
        at_bound = any(np.isclose(v, b, rtol=1e-3) for v, b in zip((fn, zeta), (lo[1], lo[2]))) or \
            any(np.isclose(v, b, rtol=1e-3) for v, b in zip((fn, zeta), (hi[1], hi[2])))
        ok = not at_bound
    except (RuntimeError, ValueError):
        fn, zeta, ok = float(f[i_peak]), zeta_hp, False
    return Resonance(float(fn), float(zeta), zeta_hp, float(10 * np.log10(peak)), bool(ok))


@dataclass(frozen=True)
class Track:
    """One peak followed across runs: ``members`` are ``(run index, frequency Hz)``."""

    kind: str                       # "speed_proportional" | "fixed" | "single"
    members: tuple[tuple[int, float], ...]

    def wavelengths_m(self, speeds_mps) -> np.ndarray:
        return np.array([speeds_mps[i] / f for i, f in self.members])


def track_peaks(speeds_mps, peaks_hz, wavelength_tolerance: float = 0.1, frequency_tolerance_hz: float = 0.3,
                frequency_tolerance_rel: float = 0.06) -> list[Track]:
    """Group the peaks of runs at several speeds into tracks and classify each.

    ``peaks_hz[i]`` are the peak frequencies of run ``i`` (towing speed ``speeds_mps[i]``).
    Two peaks of runs at different speeds are linked as *speed-proportional* when their
    wavelengths agree within ``wavelength_tolerance`` (relative) and as *fixed* when their
    frequencies agree within ``max(frequency_tolerance_hz, frequency_tolerance_rel · f)``; a peak
    takes the kind with more links (ties: speed-proportional, the rarer coincidence when speeds
    differ by 2x or more), links are joined transitively within a kind, and a peak with no
    link is a ``single`` track.
    """
    v = np.asarray(speeds_mps, dtype=float)
    nodes = [(i, float(f)) for i, fs in enumerate(peaks_hz) for f in fs]
    n = len(nodes)
    lam = np.array([v[i] / f for i, f in nodes])
    run = np.array([i for i, _ in nodes], dtype=int)
    freq = np.array([f for _, f in nodes])
    other = (run[:, None] != run[None, :]) & ~np.isclose(v[run][:, None], v[run][None, :])
    link_lam = other & (np.abs(lam[:, None] / lam[None, :] - 1) <= wavelength_tolerance)
    tol_f = np.maximum(frequency_tolerance_hz, frequency_tolerance_rel * np.minimum.outer(freq, freq))
    link_f = other & (np.abs(freq[:, None] - freq[None, :]) <= tol_f)
    kind = np.where(link_lam.sum(1) >= link_f.sum(1), "speed_proportional", "fixed")
    kind[(link_lam.sum(1) == 0) & (link_f.sum(1) == 0)] = "single"
    parent = list(range(n))

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a in range(n):
        for b in range(a + 1, n):
            same = kind[a] == kind[b]
            if same and ((kind[a] == "speed_proportional" and link_lam[a, b]) or (kind[a] == "fixed" and link_f[a, b])):
                parent[root(a)] = root(b)
    groups: dict[int, list[int]] = {}
    for a in range(n):
        groups.setdefault(root(a), []).append(a)
    tracks = []
    for members in groups.values():
        # one peak per run: keep the one closest to the track's median wavelength / frequency
        k = kind[members[0]]
        key = lam if k == "speed_proportional" else freq
        centre = np.median(key[members])
        best: dict[int, int] = {}
        for a in members:
            if run[a] not in best or abs(key[a] - centre) < abs(key[best[run[a]]] - centre):
                best[run[a]] = a
        k = k if len(best) >= 2 else "single"   # linked only through peaks that joined another kind
        tracks.append(Track(str(k), tuple(sorted((int(run[a]), float(freq[a])) for a in best.values()))))
    return sorted(tracks, key=lambda t: (t.kind != "speed_proportional", t.kind == "single", t.members[0][1]))


def refine_peak_frequencies(f_hz: np.ndarray, psd_db: np.ndarray, idx) -> np.ndarray:
    """Sub-bin peak frequencies by fitting a parabola through each peak bin and its neighbours (dB).

    Welch bins are 0.25 Hz wide: at 1.1 m/s that is 8 % of the furrow pass frequency, too
    coarse to tell 0.36 m from 0.33 m. The parabola's vertex (the standard quadratic
    interpolation of a windowed spectrum's log magnitude) is accurate to a small fraction of a bin.
    """
    idx = np.asarray(idx, dtype=int)
    out = f_hz[idx].astype(float)
    df = f_hz[1] - f_hz[0]
    for n, i in enumerate(idx):
        if 0 < i < len(psd_db) - 1:
            a, b, c = psd_db[i - 1], psd_db[i], psd_db[i + 1]
            curvature = a - 2 * b + c
            if curvature < 0:
                out[n] += df * 0.5 * (a - c) / curvature
    return out


def match_length(wavelength_m: float, known_lengths_m: dict[str, float], tolerance: float = 0.12,
                 harmonics=(1, 2, 3)) -> tuple[str, int, float] | None:
    """The known length that best explains ``wavelength_m`` as ``L / k`` (k a harmonic) within
    ``tolerance`` (relative): ``(name, k, L)``, or None.

    Matches are ranked by relative error times the harmonic order: a harmonic is a weaker
    input and a less specific explanation (the candidates ``L / k`` crowd together as k grows),
    so with 0.25 Hz bins the 0.36 m furrow spacing as a fundamental beats the opener-packer
    distance's second harmonic (0.33 m) for a 0.34 m peak, while an exact harmonic still wins."""
    best = None
    for name, length in known_lengths_m.items():
        for k in harmonics:
            err = abs(wavelength_m / (length / k) - 1)
            if err <= tolerance and (best is None or err * k < best[0]):
                best = (err * k, name, k, length)
    return None if best is None else best[1:]
