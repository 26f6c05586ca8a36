"""Helpers for the reference tests: hand-made run summaries and minimal reference trees."""
import copy

import numpy as np

from drillrig.reference.evaluate import Ensemble
from drillrig.reference.measures import RunSummary
from drillrig.reference.schema import Condition

F_HZ = np.arange(0.0, 50.0 + 1e-9, 0.25)
LENGTHS = {"furrow": 0.36, "opener_packer": 0.66}


def gaussian_psd(peaks, floor=1e-6):
    """A PSD (units²/Hz) that is a sum of Gaussian peaks [(f0, height, width)] over a small floor:
    10 log10 of one Gaussian is a parabola, so a parabola through three bins recovers f0 exactly."""
    p = np.full(F_HZ.shape, floor)
    for f0, h, w in peaks:
        p = p + h * np.exp(-0.5 * ((F_HZ - f0) / w) ** 2)
    return p


def summary(variance=1.0, mean=0.0, psd=None, coherence=None, duration_s=60.0, signal="ru_accel_z"):
    psd = gaussian_psd([(5.0, 1.0, 0.4)]) if psd is None else psd
    coh = {} if coherence is None else {("ru_accel_z", "boom_accel_z"): coherence}
    return RunSummary(F_HZ, {signal: psd, "boom_accel_z": psd, "pw_force": psd},
                      {signal: variance, "boom_accel_z": variance / 10, "pw_force": 1.0},
                      {signal: 0.0, "boom_accel_z": 0.0, "pw_force": mean}, coh, duration_s)


def cond(v=2.2, p=5500.0, d=25.0):
    return Condition(v, p, d)


def ensemble(runs, **kw):
    return Ensemble(runs, LENGTHS, **kw)


BASE_STATEMENT = {"id": "s1", "group": "g", "section": "4.3.1", "quote": "words", "kind": "ratio",
                  "quantity": {"measure": "variance", "signal": "ru_accel_z"},
                  "from": {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25},
                  "to": {"pressure_kpa": 8275}, "value": -20, "units": "%", "tolerance": 0.5}


def reference_tree(*statements, runs=None):
    tree = {"schema": "drillrig.reference", "version": 1, "name": "test",
            "statements": [copy.deepcopy(s) for s in (statements or (BASE_STATEMENT,))]}
    if runs is not None:
        tree["runs"] = runs
    return tree


def statement(**changes):
    s = copy.deepcopy(BASE_STATEMENT)
    for k, v in changes.items():
        if v is None:
            s.pop(k, None)
        else:
            s[k] = v
    return s
