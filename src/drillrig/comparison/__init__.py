"""Model vs measurement: per-band errors, log-spectral distance with its uncertainty,
peak matching and the sentences that say where the model fails.

``compare(measured, [model, …]) -> Comparison``; kernels in :mod:`.metrics`.
``diagnose(runs) -> Diagnosis``: which missing effect explains the misfit, over runs at several speeds.
"""
from drillrig.comparison.compare import Comparison, Settings, compare
from drillrig.comparison.diagnose import Diagnosis, diagnose

__all__ = ["Comparison", "Settings", "compare", "Diagnosis", "diagnose"]
