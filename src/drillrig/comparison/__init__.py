"""Model vs measurement: per-band errors, log-spectral distance with its uncertainty,
peak matching and the sentences that say where the model fails; calibration of the baseline
and the diagnosis of what it lacks.

``compare(measured, [model, …]) -> Comparison``; kernels in :mod:`.metrics` and :mod:`.likelihood`.
``calibrate(runs or target, …) -> Calibration``: fit the baseline's uncertain parameters.
``diagnose(runs) -> Diagnosis``: which missing effect explains the misfit, over runs at several speeds.
"""
from drillrig.comparison.calibrate import Calibration, CalibrationTarget, Residuals, calibrate
from drillrig.comparison.compare import Comparison, Settings, compare
from drillrig.comparison.diagnose import Diagnosis, diagnose
from drillrig.comparison.targets import MeasuredRun, SpectralTarget

__all__ = ["Comparison", "Settings", "compare", "Diagnosis", "diagnose", "Calibration", "CalibrationTarget",
           "Residuals", "calibrate", "MeasuredRun", "SpectralTarget"]
