"""Model vs measurement: per-band errors, log-spectral distance with its uncertainty,
peak matching and the sentences that say where the model fails; calibration of the baseline
(the diagnosis of what it lacks is :mod:`drillrig.diagnosis`, above this and the reference).

``compare(measured, [model, …]) -> Comparison``; kernels in :mod:`.metrics` and :mod:`.likelihood`.
``calibrate(runs or target, …) -> Calibration``: fit the baseline's uncertain parameters.
"""
from drillrig.utils.lazy import lazy_exports

_EXPORTS = {
    "Calibration": "calibrate", "CalibrationTarget": "calibrate", "Residuals": "calibrate", "calibrate": "calibrate",
    "Comparison": "compare", "Settings": "compare", "compare": "compare",
    "MeasuredRun": "targets", "SpectralTarget": "targets",
}
__all__ = ["Comparison", "Settings", "compare", "Calibration", "CalibrationTarget",
           "Residuals", "calibrate", "MeasuredRun", "SpectralTarget"]
__getattr__ = lazy_exports(__name__, _EXPORTS)   # nothing heavy loads until used: `drillrig compare --help` is quick
