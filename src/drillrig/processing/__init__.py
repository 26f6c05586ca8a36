"""Processing: pure kernels (``filters``, ``gravity``, ``linkage``, ``steady``, ``spectra``)
chained by :func:`process_run`; :func:`analyse_run` recomputes ``/analysis`` of a run
that already has ``/processed`` (simulated runs)."""
from drillrig.processing.pipeline import ProcessingOptions, analyse_run, analyse_signals, process_run
from drillrig.processing.results import Coherence, ProcessingResult, Spectrum, VarianceTable

__all__ = ["ProcessingOptions", "process_run", "analyse_run", "analyse_signals", "ProcessingResult",
           "Spectrum", "VarianceTable", "Coherence"]
