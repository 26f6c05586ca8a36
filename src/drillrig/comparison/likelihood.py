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
from scipy import linalg, special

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


def log_ratio_isf_db(p_upper, dof_measured, dof_model=np.inf) -> np.ndarray:
    """The level (dB) that ``measured − model`` exceeds with probability ``p_upper`` when the model is
    right: ``10·log10`` of the upper quantile of F(ν, μ) (of χ²_ν/ν for ``μ = inf``).  Heavier than a
    Gaussian's of the same sd at few dof (ν 13, μ 10: 9.2 dB at 0.1 % against 8.4)."""
    p, nu, mu = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (p_upper, dof_measured, dof_model)))
    fin = np.isfinite(mu)
    q = np.where(fin, special.fdtri(nu, np.where(fin, mu, 1.0), 1.0 - p), special.chdtri(nu, p) / nu)
    return metrics.to_db(q)


def log_ratio_noise_db(gaussian_measured, gaussian_model, dof_measured, dof_model=np.inf) -> np.ndarray:
    """``measured − model`` (dB) when the model is right, from two independent standard-normal draws
    whose correlation across bins is the Welch bins' (a Gaussian copula): each side is
    ``10·log10(χ²/dof)`` at its own dof, so the residual has Fisher's z tails rather than a
    Gaussian's — the model ensemble's deep chance notches make its upper tail heavy."""
    def side(g, dof):
        dof = np.asarray(dof, dtype=float)
        inf = ~np.isfinite(dof)
        half = np.where(inf, 1.0, dof / 2.0)
        x = special.gammaincinv(half, special.ndtr(np.asarray(g, dtype=float))) / half
        return np.where(inf, 0.0, metrics.to_db(np.where(inf, 1.0, x)))
    return side(gaussian_measured, dof_measured) - side(gaussian_model, dof_model)


def bin_correlation_matrix(n_bins: int, r) -> np.ndarray:
    """The banded Toeplitz correlation ``R[j, k] = r[|j − k|]`` of ``n_bins`` consecutive Welch bins
    (``r`` from :func:`metrics.bin_correlation`; for Hann at 50 % overlap ``[1, 4/9, 1/36]``)."""
    r = np.asarray(r, dtype=float)
    col = np.zeros(n_bins)
    col[: min(n_bins, r.size)] = r[:n_bins]
    return linalg.toeplitz(col)


# ------------------------------------------------------------------------------------------
# The likelihoods a diagnosis target supplies to the effect test (:mod:`.effect_test`)
# ------------------------------------------------------------------------------------------
# A likelihood scores the data ``y`` against a model ``x`` through ``t = y − x`` entry by entry:
# ``deviance(t)`` (≥ 0, 0 at a perfect fit, ≈ χ²₁ per entry when the model is right) and its first
# two derivatives, which the effect test's Newton refit of the baseline uses.  Its parameters are
# given per *unit* (a run, a statement: what is held out); :meth:`per_entry` broadcasts them over
# the entries of a unit (signals × bins) and :meth:`masked` keeps the entries of the fitted units.
class FisherZ:
    """Fisher's z for Welch log-PSD ratios (the module docstring): ``ν`` measured and ``μ`` model dof.

    ``dof_model = inf`` is Whittle's limit."""

    newton_iterations = 3

    def __init__(self, dof_measured, dof_model=np.inf):
        self.dof_measured = np.asarray(dof_measured, dtype=float)
        self.dof_model = np.broadcast_to(np.asarray(dof_model, dtype=float), self.dof_measured.shape)

    def per_entry(self, shape) -> FisherZ:
        """The dof broadcast from the units' axis (the first of ``shape``) over their entries."""
        def spread(a):
            return np.broadcast_to(np.reshape(a, (-1,) + (1,) * (len(shape) - 1)), tuple(shape))
        return FisherZ(spread(self.dof_measured), spread(self.dof_model))

    def masked(self, mask) -> FisherZ:
        return FisherZ(self.dof_measured[mask], self.dof_model[mask])

    def joined(self, other: FisherZ) -> FisherZ:
        """The units of ``other`` after these (a planned run beside the measured ones)."""
        return FisherZ(np.concatenate([self.dof_measured, other.dof_measured]),
                       np.concatenate([self.dof_model, other.dof_model]))

    def deviance(self, t) -> np.ndarray:
        nu, mu = self.dof_measured, self.dof_model
        if np.all(np.isfinite(mu)):          # the log-F form, overflow-safe for large t
            a = nu / mu
            return np.maximum(-nu * t + (nu + mu) * (np.log1p(a * np.exp(np.minimum(t, 50.0))) - np.log1p(a)), 0.0)
        return deviance(t, nu, mu)

    def derivatives(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``dD/dt`` and ``d²D/dt²``."""
        nu, mu = self.dof_measured, self.dof_model
        e = np.exp(np.minimum(t, 50.0))
        if np.all(np.isfinite(mu)):
            ae = (nu / mu) * e
            q = ae / (1.0 + ae)
            return -nu + (nu + mu) * q, (nu + mu) * q * (1.0 - q)
        fin = np.isfinite(mu)
        ae = np.where(fin, nu / np.where(fin, mu, 1.0), 0.0) * e
        q = ae / (1.0 + ae)
        return (np.where(fin, -nu + (nu + mu) * q, nu * (e - 1.0)),
                np.where(fin, (nu + mu) * q * (1.0 - q), nu * e))


class Gaussian:
    """Standardised Gaussian errors: ``t`` is already in standard uncertainties, ``D(t) = t²``.

    Quadratic, so one Newton step of the baseline refit is its exact minimum."""

    newton_iterations = 1

    def per_entry(self, shape) -> Gaussian:
        return self

    def masked(self, mask) -> Gaussian:
        return self

    @staticmethod
    def deviance(t) -> np.ndarray:
        return np.square(t)

    @staticmethod
    def derivatives(t) -> tuple[np.ndarray, np.ndarray]:
        return 2.0 * np.asarray(t), np.full(np.shape(t), 2.0)
