"""Which physics does the model lack?  One diagnosis engine over two targets.

``diagnose(runs) -> Diagnosis`` (:mod:`.runs`): over measured runs at several speeds, the runs the
units of :class:`~drillrig.comparison.targets.SpectralTarget`;
``diagnose_reference(reference, …) -> ReferenceDiagnosis`` (:mod:`.reference`): over a measured
reference's calibration statements (:class:`~drillrig.reference.target.ReferenceTarget`).  Both are
the engine of :mod:`.selection` over the :class:`~.protocol.DiagnosisTarget` protocol (the null,
the refit, the confirmation and the stepwise rounds are written once), and both pages are written
by :mod:`.report`.
"""
from drillrig.utils.lazy import lazy_exports

_EXPORTS = {
    "Diagnosis": "runs", "diagnose": "runs", "ReferenceDiagnosis": "reference", "diagnose_reference": "reference",
    "DiagnosisTarget": "protocol",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)   # nothing heavy loads until used: `drillrig diagnose --help` is quick
