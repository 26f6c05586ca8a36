"""Shared helpers for the simulator tests: runs simulated once per session, row-unit acceleration, Welch PSD."""
from functools import lru_cache

import numpy as np
from scipy.signal import welch

from drillrig.simulation import Conditions, simulate


@lru_cache(maxsize=64)
def cached_run(speed, pressure=5500.0, depth=25.0, duration=30.0, seed=7, switches=(), overrides=()):
    return simulate(Conditions(speed, pressure, depth, duration, seed), switches=dict(switches),
                    overrides=dict(overrides))


def ru_accel(res):
    """Row-unit vertical acceleration (earth frame, noise-free) over the steady window, at the sim rate."""
    from drillrig.simulation import integrator as K

    t0, t1 = res.window_s
    sel = (res.t_s >= t0) & (res.t_s < t1)
    return res.out[sel, K.O_A_RU + 1]


def psd(x, fs, resolution_hz=0.25):
    return welch(x - np.mean(x), fs=fs, nperseg=int(round(fs / resolution_hz)), noverlap=None)
