"""Helpers for the effect tests: short runs with and without an effect on the same seed
(common random numbers), steady-window kernel records, band powers."""
import numpy as np
from scipy.signal import welch

from drillrig.simulation import Conditions, simulate
from drillrig.simulation import integrator as K

FS_HZ = 400.0                      # kernel rate (dt = 2.5 ms)
FURROW_WAVELENGTH_M = 0.254 / np.sin(np.radians(45.0))    # 0.359 m (thesis 3.6.1)
RU_ACCEL_Z = K.O_A_RU + 1          # row unit 1 vertical acceleration (what ru_accel_z measures)
RU_LINK = K.O_Q + 3                # row unit 1 link angle
RU_LINK_RATE = K.O_QD + 3


def steady(res) -> np.ndarray:
    """Kernel record over the steady window (after the settling time)."""
    return res.out[int(round(res.window_s[0] / res.dt_s)):]


def run(speed_mps, effects=None, duration_s=10.0, seed=1, **kw):
    return simulate(Conditions(speed_mps, 5500.0, 25.0, duration_s, seed), effects=effects, **kw)


def band_power(x, f_lo, f_hi, nperseg=1024):
    f, p = welch(x - x.mean(), fs=FS_HZ, nperseg=nperseg)
    sel = (f >= f_lo) & (f <= f_hi)
    return float(p[sel].sum() * (f[1] - f[0]))
