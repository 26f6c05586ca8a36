"""What every result drillrig builds shares: JSON-ready numbers, the JSON file, the printed table.

A result (:class:`~drillrig.comparison.compare.Comparison`, :class:`~drillrig.comparison.calibrate.Calibration`,
:class:`~drillrig.reference.compare.ReferenceComparison`, :class:`~drillrig.diagnosis.runs.Diagnosis`,
:class:`~drillrig.diagnosis.reference.ReferenceDiagnosis`) says itself in ``table()`` and its numbers
in ``to_json()``; :class:`Result` prints the one and writes the other, so every ``--json`` file is
written the same way (:func:`drillrig.runfile.safeio.write_json_output`: atomic, no NaN).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def plain(x):
    """JSON-ready: numpy scalars/arrays to Python, NaN to None, bytes to text."""
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [plain(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, bytes):
        return x.decode()
    return x


class Result:
    """A result with ``table()`` (its words) and ``to_json()`` (its numbers): printed as the table,
    written as the JSON."""

    def __str__(self) -> str:
        return self.table()

    def write_json(self, path: str | os.PathLike) -> Path:
        """``to_json()`` to ``path`` (its folder made; the file replaced atomically)."""
        from drillrig.runfile.safeio import write_json_output

        return write_json_output(path, self.to_json())
