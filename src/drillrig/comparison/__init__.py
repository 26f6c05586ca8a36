"""Model vs measurement: per-band errors, log-spectral distance with its uncertainty,
peak matching and the sentences that say where the model fails.

``compare(measured, [model, …]) -> Comparison``; kernels in :mod:`.metrics`.
"""
from drillrig.comparison.compare import Comparison, Settings, compare

__all__ = ["Comparison", "Settings", "compare"]
