"""Shared by the ground-speed and residual tests: simulated runs at four speeds and their spectra,
processed in memory exactly as ``diagnose`` processes its model runs."""
from functools import lru_cache

import numpy as np

from drillrig.comparison import metrics
from drillrig.processing import spectra
from drillrig.processing.results import Spectrum
from drillrig.simulation import Conditions, simulate_many

SPEEDS_MPS = (1.1, 2.2, 3.3, 4.4)
SIGNALS = ("ru_accel_z", "pw_force", "sf_accel_z", "boom_accel_z")
DURATION_S = 24.0


def spectrum_of(processed: dict, run_id: str = "", signals=SIGNALS) -> Spectrum:
    """Welch PSDs (0.25 Hz, Hann, 50 %) of processed 100 Hz signals, as the processing code makes them."""
    psd = {}
    for sig in signals:
        f, psd[sig] = spectra.welch_psd(processed[sig], 100.0)
    n = spectra.n_welch_segments(processed[signals[0]].size, 100.0)
    return Spectrum(f, psd, {}, 0.25, 0.5, "hann", n, run_id)


def _spectrum_of_result(result) -> Spectrum:
    """Module-level (picklable): the workers reduce each simulation to its spectrum."""
    return spectrum_of(result.processed(), result.conditions.label())


def simulate_spectra(speeds_mps, seeds, *, duration_s=DURATION_S, factor=1.0, **kwargs) -> list[Spectrum]:
    """One spectrum per (speed, seed), speed-major; the machine moves at ``factor`` × the speed."""
    conds = [Conditions(round(factor * v, 6), 5500.0, 25.0, duration_s, s) for v in speeds_mps for s in seeds]
    return simulate_many(conds, workers=2, transform=_spectrum_of_result, **kwargs)


@lru_cache(maxsize=4)
def model_levels(seeds=(0, 1), duration_s=DURATION_S, speeds_mps=SPEEDS_MPS):
    """The baseline model at the set speeds: ``{signal: (n_speeds, n_bins)}`` ensemble-median dB over ``seeds``,
    the per-bin dB scatter of that median, and the frequency axis."""
    specs = simulate_spectra(speeds_mps, seeds, duration_s=duration_s)
    n = len(seeds)
    levels = {sig: np.array([np.median([metrics.to_db(specs[i * n + j].psd[sig]) for j in range(n)], axis=0)
                             for i in range(len(speeds_mps))]) for sig in SIGNALS}
    dof = metrics.welch_dof(specs[0].n_segments, 100.0, 0.25, 0.5, "hann")
    return levels, float(metrics.db_std(dof)) / np.sqrt(n), specs[0].frequency_hz
