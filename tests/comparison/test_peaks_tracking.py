"""Peak tracking across speeds, resonance fits and length matching, on cases with known answers."""
import numpy as np
import pytest
from scipy import signal

from drillrig.comparison.peaks_tracking import fit_resonance, match_length, track_peaks
from drillrig.diagnosis.runs import known_lengths_m

SPEEDS = [1.1, 2.2, 3.3, 4.4]


def _sdof_record(fn_hz, zeta, fs_hz=100.0, duration_s=2000.0, seed=0):
    """White noise through a 2nd-order oscillator (bilinear transform of wn²/(s² + 2ζwn s + wn²))."""
    wn = 2 * np.pi * fn_hz
    b, a = signal.bilinear([wn**2], [1, 2 * zeta * wn, wn**2], fs=fs_hz)
    x = np.random.default_rng(seed).standard_normal(int(duration_s * fs_hz))
    return signal.lfilter(b, a, x)


@pytest.mark.parametrize("fn_hz, zeta", [(4.0, 0.02), (3.2, 0.08), (6.0, 0.2)])
def test_the_windowed_sdof_fit_recovers_frequency_and_damping(fn_hz, zeta):
    x = _sdof_record(fn_hz, zeta)
    f, p = signal.welch(x, fs=100.0, nperseg=400, noverlap=200)
    r = fit_resonance(f, p, f[np.argmax(p)], resolution_hz=0.25)
    assert r.fit_ok
    assert r.fn_hz == pytest.approx(fn_hz, rel=0.02)
    assert r.zeta == pytest.approx(zeta, rel=0.2)


def test_half_power_overstates_light_damping_that_the_fit_gets_right():
    # 2 ζ fn = 0.16 Hz is narrower than the 0.25 Hz resolution: Welch leakage widens the peak
    x = _sdof_record(4.0, 0.02)
    f, p = signal.welch(x, fs=100.0, nperseg=400, noverlap=200)
    r = fit_resonance(f, p, f[np.argmax(p)], resolution_hz=0.25)
    assert r.zeta_half_power > 1.5 * 0.02
    assert abs(r.zeta - 0.02) < abs(r.zeta_half_power - 0.02)


def test_tracks_separate_speed_proportional_fixed_and_single_peaks():
    furrow = [v / 0.36 for v in SPEEDS]           # 3.06, 6.11, 9.17, 12.2 Hz
    peaks = [[furrow[i], 4.0 + 0.05 * i] for i in range(4)]
    peaks[2].append(7.3)                         # seen once
    tracks = track_peaks(SPEEDS, peaks)
    kinds = sorted((t.kind, len(t.members)) for t in tracks)
    assert kinds == [("fixed", 4), ("single", 1), ("speed_proportional", 4)]
    sp = next(t for t in tracks if t.kind == "speed_proportional")
    assert np.allclose(sp.wavelengths_m(SPEEDS), 0.36)
    fixed = next(t for t in tracks if t.kind == "fixed")
    assert [f for _, f in fixed.members] == pytest.approx([4.0, 4.05, 4.1, 4.15])


def test_a_peak_seen_at_two_speeds_only_is_still_tracked():
    tracks = track_peaks([1.1, 2.2], [[1.1 / 0.66], [2.2 / 0.66]])
    assert [(t.kind, len(t.members)) for t in tracks] == [("speed_proportional", 2)]


def test_known_lengths_follow_the_parameter_set_and_match_harmonics():
    lengths = known_lengths_m()
    assert lengths["furrow spacing along travel"] == pytest.approx(0.254 / np.sin(np.pi / 4))
    assert lengths["packer-wheel circumference"] == pytest.approx(2 * np.pi * 0.23)
    assert match_length(0.35, lengths)[:2] == ("furrow spacing along travel", 1)
    assert match_length(2 * np.pi * 0.23 / 2, lengths)[:2] == ("packer-wheel circumference", 2)
    assert match_length(5.0, lengths) is None


def test_a_fundamental_match_wins_over_a_closer_harmonic():
    """0.34 m: the 0.36 m furrow spacing as its fundamental (5.6 % off) rather than the
    0.66 m opener-packer distance's 2nd harmonic (3 % off)."""
    from drillrig.comparison.peaks_tracking import match_length

    lengths = {"furrow spacing along travel": 0.36, "opener-to-packer distance": 0.66}
    assert match_length(0.34, lengths)[:2] == ("furrow spacing along travel", 1)
    assert match_length(0.33, {"opener-to-packer distance": 0.66})[:2] == ("opener-to-packer distance", 2)
    assert match_length(0.50, lengths) is None


def test_peak_frequencies_are_refined_below_the_bin_width():
    """A tone between bins: the refined Welch peak lands within 0.03 Hz of the true frequency."""
    from scipy.signal import welch

    from drillrig.comparison.peaks_tracking import refine_peak_frequencies

    fs, f0 = 100.0, 3.06
    t = np.arange(0, 120, 1 / fs)
    x = np.sin(2 * np.pi * f0 * t) + 0.01 * np.random.default_rng(0).standard_normal(t.size)
    f, p = welch(x, fs=fs, nperseg=400)
    db = 10 * np.log10(p)
    k = int(np.argmax(db))
    assert abs(f[k] - f0) > 0.05                       # the bin alone is off by ~0.06 Hz
    assert abs(refine_peak_frequencies(f, db, [k])[0] - f0) < 0.03
