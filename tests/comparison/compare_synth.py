"""Test spectra synthesised from noise with known PSDs, straight through scipy.signal.

Every Spectrum here is ``scipy.signal.welch`` of a realisation (Hann, 0.25 Hz, 50 %
overlap, 60 s at 100 Hz: 29 segments), put in drillrig's ``Spectrum`` container.
"""
import numpy as np
from scipy import signal

from drillrig.processing.results import Spectrum

FS_HZ = 100.0
N = 6000
NPERSEG = 400
N_SEGMENTS = (N - NPERSEG) // (NPERSEG // 2) + 1
SIG = "ru_accel_z"
# a resonance at 3.5 Hz over a low-passed background: a smooth coloured spectrum
_B_RES, _A_RES = signal.iirpeak(3.5, 2.0, FS_HZ)
_B_LP, _A_LP = signal.butter(2, 12.0, fs=FS_HZ)


def realisation(rng, extra_tone_hz=None, tone_amplitude=0.0, n=None):
    """One realisation (``n=None``) or ``n`` of them as rows."""
    shape = (N,) if n is None else (n, N)
    x = signal.lfilter(_B_RES, _A_RES, rng.standard_normal(shape)) \
        + 0.3 * signal.lfilter(_B_LP, _A_LP, rng.standard_normal(shape))
    if extra_tone_hz is not None:
        x = x + tone_amplitude * np.sin(2 * np.pi * extra_tone_hz * np.arange(N) / FS_HZ + rng.uniform(0, 2 * np.pi))
    return x


def welch(x):
    return signal.welch(x, FS_HZ, window="hann", nperseg=NPERSEG, noverlap=NPERSEG // 2)


def spectrum(x_or_psd, run_id="r", f=None, signal_name=SIG, units="m/s^2"):
    """A Spectrum from a time series (Welch) or from ``(f, psd)`` given directly."""
    if f is None:
        f, p = welch(x_or_psd)
    else:
        p = x_or_psd
    return Spectrum(frequency_hz=f, psd={signal_name: p}, units={signal_name: units}, resolution_hz=0.25,
                    overlap=0.5, window="hann", n_segments=N_SEGMENTS, run_id=run_id)
