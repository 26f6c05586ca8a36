"""What calibrate fits a model to: the target protocol.

:class:`CalibrationTarget` (the conditions to simulate, a per-simulation summary, residuals from
the summaries) with the :class:`Residuals` a target returns; what the diagnosis engine needs on
top is :class:`drillrig.diagnosis.protocol.DiagnosisTarget`.  Their own module so that the targets
(:mod:`.targets`, :mod:`drillrig.reference.target`), the fit (:mod:`.calibrate`) and the engine
depend on the protocols, not on each other.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from drillrig.utils.errors import DrillrigError


@dataclass
class Residuals:
    """What a target returns for one model.

    Parameters
    ----------
    values : array_like
        Model − target, in the target's units.
    sigma : array_like
        Their standard uncertainties (measurement and the model ensemble's spread combined), > 0.
    labels : sequence of str, optional
        One per entry, for reports.
    correlation : array or sparse matrix, optional
        The correlation of ``values / sigma``; None for independent entries.
    """

    values: np.ndarray
    sigma: np.ndarray
    labels: Sequence[str] | None = None
    correlation: Any = None

    def __post_init__(self):
        self.values = np.asarray(self.values, dtype=float).ravel()
        self.sigma = np.asarray(self.sigma, dtype=float).ravel()
        if self.values.shape != self.sigma.shape:
            raise DrillrigError(f"residuals: {self.values.size} values but {self.sigma.size} uncertainties")
        if not np.all(self.sigma > 0):
            raise DrillrigError("residuals: every standard uncertainty must be > 0")

    @property
    def normalised(self) -> np.ndarray:
        """``values / sigma``: about N(0, 1) each when the model is right."""
        return self.values / self.sigma

    @property
    def chi2(self) -> float:
        return float(np.sum(self.normalised**2))


@runtime_checkable
class CalibrationTarget(Protocol):
    """What :func:`calibrate` fits the model to.

    * ``conditions()`` — the :class:`~drillrig.simulation.Conditions` to simulate (their ``seed`` is
      replaced by each of the calibration's terrain seeds);
    * ``summarise(result)`` — a small, picklable summary of one
      :class:`~drillrig.simulation.SimulationResult` (it runs in the worker that simulated it; must
      be a picklable callable, e.g. a module-level function or a small dataclass);
    * ``residuals(summaries)`` — :class:`Residuals` from ``summaries[i][j]``, the summary of
      condition ``i`` at seed ``j`` (model − target with standard uncertainties that include the
      seed-to-seed spread);
    * ``describe()`` — one line saying what the target is (recorded in the calibrated set).
    """

    def describe(self) -> str: ...

    def conditions(self) -> Sequence[Any]: ...

    def summarise(self, result: Any) -> Any: ...

    def residuals(self, summaries: Sequence[Sequence[Any]]) -> Residuals: ...
