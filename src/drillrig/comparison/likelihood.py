"""The likelihood of a measured Welch spectrum given a model ensemble (pure kernels).

Whittle (1953): each bin of a Welch PSD estimate ``Y`` of a stationary process with spectrum
``S`` is ``S · χ²_ν / ν`` (ν from the segment count and overlap, :func:`metrics.welch_dof`).
The model's expected spectrum is not known exactly either: it is the mean ``X`` of ``M``
ensemble members (terrain seeds), each a Welch estimate with ``ν_m`` dof, so
``X = S_model · χ²_μ / μ`` with ``μ = M·ν_m``.  If the model is right (``S = S_model``), the ratio
``Y / X`` is F-distributed with ``(ν, μ)`` dof, and ``t = ln(Y / X)`` follows Fisher's
z-distribution, whose log-density is

    ln f(t) = (ν/2)·t − ((ν + μ)/2)·ln(1 + (ν/μ)·e^t) + const,

maximal at ``t = 0``.  Its *deviance* ``D(t) = 2·[ln f(0) − ln f(t)]`` is ≥ 0 and ≈ χ²₁ per bin;
for ``μ → ∞`` (the model spectrum known exactly) it is Whittle's ``ν·(e^t − 1 − t)``.  So the
model ensemble's own spread is folded into the likelihood rather than ignored.

The signed square roots ``d = sign(t)·√D`` (deviance residuals) are close to standard normal
and are what a least-squares fit minimises (``Σ d² = −2 ln L + const``).  Neighbouring Welch
bins are correlated through the window (:func:`bin_correlation_matrix`): a fit that weights the
bins as independent is unbiased but counts each bin's information about twice, which its
covariance must correct (the calibration's sandwich estimate does).
"""
from __future__ import annotations

import numpy as np
from scipy import linalg

from drillrig.comparison import metrics

NEPER_PER_DB = np.log(10.0) / 10.0


def log_ratio(measured_psd, model_psd) -> np.ndarray:
    """``t = ln(measured / model)`` per bin (nepers of power; ×4.343 for dB)."""
    return NEPER_PER_DB * (metrics.to_db(measured_psd) - metrics.to_db(model_psd))


def deviance(t, dof_measured, dof_model=np.inf) -> np.ndarray:
    """Per-bin deviance ``D(t)`` of the log ratio ``t = ln(Y/X)`` (see the module docstring).

    ``dof_model = inf`` gives Whittle's ``ν (e^t − 1 − t)``.  Broadcasts over its arguments."""
    t = np.asarray(t, dtype=float)
    nu = np.asarray(dof_measured, dtype=float)
    mu = np.asarray(dof_model, dtype=float)
    whittle = nu * np.expm1(t) - nu * t
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.log(nu) - np.log(mu)          # ln(ν/μ); −inf for μ = inf
        f_dev = -nu * t + (nu + mu) * (np.logaddexp(0.0, a + t) - np.logaddexp(0.0, a))
    out = np.where(np.isfinite(mu), f_dev, whittle)
    return np.maximum(out, 0.0)


def deviance_residuals(t, dof_measured, dof_model=np.inf) -> np.ndarray:
    """``sign(t)·√D(t)``: approximately N(0, 1) per bin when the model is right."""
    t = np.asarray(t, dtype=float)
    return np.sign(t) * np.sqrt(deviance(t, dof_measured, dof_model))


def log_likelihood(measured_psd, model_psd, dof_measured, dof_model=np.inf) -> float:
    """``ln L`` of the measured bins given the model ensemble mean, up to a model-independent constant
    (``−½ Σ D``): larger is better; differences between models are log-likelihood ratios."""
    return float(-0.5 * np.sum(deviance(log_ratio(measured_psd, model_psd), dof_measured, dof_model)))


def bin_correlation_matrix(n_bins: int, r) -> np.ndarray:
    """The banded Toeplitz correlation ``R[j, k] = r[|j − k|]`` of ``n_bins`` consecutive Welch bins
    (``r`` from :func:`metrics.bin_correlation`; for Hann at 50 % overlap ``[1, 4/9, 1/36]``)."""
    r = np.asarray(r, dtype=float)
    col = np.zeros(n_bins)
    col[: min(n_bins, r.size)] = r[:n_bins]
    return linalg.toeplitz(col)
