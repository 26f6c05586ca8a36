"""What the diagnosis engine tests candidate effects against: :class:`DiagnosisTarget`.

A :class:`~drillrig.comparison.protocol.CalibrationTarget` (what calibrate fits) with what the
engine (:mod:`.selection`) needs on top: the data as units, a likelihood, null data, a summary
error per unit.  :class:`~drillrig.comparison.targets.SpectralTarget` (``diagnose RUN…``) and
:class:`~drillrig.reference.target.ReferenceTarget` (``diagnose --reference``) are the two.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from drillrig.comparison.protocol import CalibrationTarget


@runtime_checkable
class DiagnosisTarget(CalibrationTarget, Protocol):
    """What the diagnosis engine (:mod:`.selection`) tests candidate effects against.

    The data are *units* (what the held-out statistic leaves out one at a time: runs, statements),
    each an array of entries:

    * ``unit_labels`` — one label per unit;
    * ``observed()`` — the data ``y`` (units, …);
    * ``model_curve(summaries)`` — the model's prediction ``x`` in the same units, from
      ``summaries[condition][seed]`` (as ``residuals`` takes them); ``y − x`` is what the
      likelihood scores;
    * ``likelihood(n_seeds)`` — the likelihood of ``y − x`` with ``n_seeds`` model seeds per
      condition (:class:`~drillrig.comparison.likelihood.FisherZ`, :class:`~drillrig.comparison.likelihood.Gaussian`);
    * ``null_data(problem, point, n, first_seed)`` — ``n`` data sets (n, units, …) the model at
      ``point`` makes, as the measurement was made (the significance threshold's null);
    * ``unit_error(x, y)`` — a summary error per unit for reports.
    """

    @property
    def unit_labels(self) -> Sequence[str]: ...

    def observed(self) -> np.ndarray: ...

    def model_curve(self, summaries: Sequence[Sequence[Any]]) -> np.ndarray: ...

    def likelihood(self, n_seeds: int) -> Any: ...

    def null_data(self, problem: Any, point: Any, n: int, first_seed: int) -> np.ndarray: ...

    def unit_error(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...
