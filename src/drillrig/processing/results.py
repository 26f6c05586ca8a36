"""Result objects that carry metadata with the data (as MNE's ``Spectrum``).

They are built by :mod:`drillrig.processing.pipeline` or read back from a run's
``/analysis`` group with ``from_run``; the kernels that compute them live in
:mod:`drillrig.processing.spectra`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from drillrig.errors import LookupNameError
from drillrig.runfile import Run


def _lookup(mapping: dict, name, what: str):
    try:
        return mapping[name]
    except KeyError:
        raise LookupNameError(f"no {what} {name!r}; known: {sorted(mapping)}") from None


@dataclass(frozen=True)
class Spectrum:
    """One-sided Welch PSDs (units²/Hz) of a run's processed signals on one frequency axis."""

    frequency_hz: np.ndarray
    psd: dict[str, np.ndarray]
    units: dict[str, str]
    resolution_hz: float
    overlap: float
    window: str
    n_segments: int = 0
    run_id: str = ""

    @property
    def signals(self) -> list[str]:
        return list(self.psd)

    def db(self, signal: str) -> np.ndarray:
        """PSD in dB re 1 unit²/Hz."""
        return 10.0 * np.log10(np.maximum(_lookup(self.psd, signal, "PSD for signal"), 1e-300))

    def peaks(self, signal: str, n: int = 3, **kw):
        """The ``n`` highest PSD peaks (see :func:`drillrig.processing.spectra.psd_peaks` for ``kw``)."""
        from drillrig.processing.spectra import psd_peaks

        return psd_peaks(self.frequency_hz, _lookup(self.psd, signal, "PSD for signal"), n=n, **kw)

    def band_power(self, signal: str, bands) -> np.ndarray:
        from drillrig.processing.spectra import band_power

        return band_power(self.frequency_hz, _lookup(self.psd, signal, "PSD for signal"), bands)

    def to_dataframe(self) -> pd.DataFrame:
        return pd.DataFrame(self.psd, index=pd.Index(self.frequency_hz, name="frequency_hz"))

    @classmethod
    def from_run(cls, run: Run) -> Spectrum:
        data, dattrs, gattrs = run.analysis("psd")
        f = data.pop("frequency_hz")
        return cls(frequency_hz=f, psd=data,
                   units={k: dattrs[k].get("signal_units", "") for k in data},
                   resolution_hz=float(gattrs["resolution_hz"]), overlap=float(gattrs["overlap"]),
                   window=str(gattrs["window"]), n_segments=int(gattrs.get("n_segments", 0)), run_id=run.run_id)


@dataclass(frozen=True)
class VarianceTable:
    """Variance of each signal with its confidence interval (honest for autocorrelated data)."""

    rows: pd.DataFrame  # index: signal; columns units, variance, ci_low, ci_high, effective_dof
    confidence: float = 0.95
    run_id: str = ""

    def __getitem__(self, signal: str) -> pd.Series:
        if signal not in self.rows.index:
            raise LookupNameError(f"no variance for signal {signal!r}; known: {list(self.rows.index)}")
        return self.rows.loc[signal]

    @classmethod
    def from_run(cls, run: Run) -> VarianceTable:
        data, dattrs, gattrs = run.analysis("variance")
        rows = pd.DataFrame([{"signal": k, "units": a.get("units", ""), "variance": float(data[k]),
                              "ci_low": a["ci_low"], "ci_high": a["ci_high"],
                              "effective_dof": a.get("effective_dof", np.nan)} for k, a in dattrs.items()])
        return cls(rows.set_index("signal"), float(gattrs.get("confidence", 0.95)), run.run_id)


@dataclass(frozen=True)
class Coherence:
    """Magnitude-squared coherence of signal pairs with the 95 % spurious-coherence threshold."""

    frequency_hz: np.ndarray
    pairs: dict[tuple[str, str], np.ndarray]
    threshold: float
    run_id: str = ""

    def __getitem__(self, pair: tuple[str, str]) -> np.ndarray:
        return _lookup(self.pairs, tuple(pair), "coherence for pair")

    @staticmethod
    def dataset_name(a: str, b: str) -> str:
        return f"{a}__{b}"

    @classmethod
    def from_run(cls, run: Run) -> Coherence:
        data, dattrs, gattrs = run.analysis("coherence")
        f = data.pop("frequency_hz")
        pairs = {(dattrs[k]["signal_a"], dattrs[k]["signal_b"]): v for k, v in data.items()}
        return cls(f, pairs, float(gattrs["threshold_95"]), run.run_id)


@dataclass(frozen=True)
class ProcessingResult:
    """What ``process_run`` produced: the processed run, its analysis, and what it noticed."""

    path: str
    run_id: str
    window_s: tuple[float, float]
    spectrum: Spectrum
    variance: VarianceTable
    coherence: Coherence | None
    events: list[tuple[float, str, str]] = field(default_factory=list)
    provenance: list[dict] = field(default_factory=list)
    rms: dict[str, float] = field(default_factory=dict)

    def summary_table(self, n_peaks: int = 3, fmax_hz: float = 25.0) -> pd.DataFrame:
        """Signal, units, RMS, variance ± CI, main PSD peaks: the table ``drillrig process`` prints."""
        rows = []
        for sig, r in self.variance.rows.iterrows():
            peaks = self.spectrum.peaks(sig, n=n_peaks, fmax_hz=fmax_hz) if sig in self.spectrum.psd else []
            rows.append({"signal": sig, "units": self.spectrum.units.get(sig, ""), "rms": self.rms.get(sig, np.nan),
                         "variance": r["variance"], "ci_low": r["ci_low"], "ci_high": r["ci_high"],
                         "peaks_hz": ", ".join(f"{p.frequency_hz:.2f}" for p in peaks)})
        return pd.DataFrame(rows).set_index("signal")
