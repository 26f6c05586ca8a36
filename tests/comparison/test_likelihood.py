"""The Whittle/F likelihood of a measured Welch spectrum given a model ensemble (comparison.likelihood).

Checked against scipy's F distribution (an independent implementation of the density) and by
Monte Carlo: bins drawn as S·χ²_ν/ν against ensemble means S·χ²_μ/μ.
"""
import numpy as np
import pytest
from scipy import stats

from drillrig.comparison import likelihood


def test_the_deviance_is_twice_the_log_density_drop_of_the_log_F_distribution():
    nu, mu = 17.0, 34.0
    t = np.linspace(-2.5, 2.5, 41)
    # ln f(t) of t = ln(F), F ~ F(nu, mu): ln f_F(e^t) + t
    logf = stats.f.logpdf(np.exp(t), nu, mu) + t
    expected = 2.0 * (logf.max() - logf)            # the mode of ln F is at t = 0 (on the grid)
    assert t[np.argmax(logf)] == pytest.approx(0.0)
    assert likelihood.deviance(t, nu, mu) == pytest.approx(expected, abs=1e-9)


def test_without_model_spread_it_is_whittles_deviance():
    t = np.linspace(-3, 3, 13)
    nu = 20.0
    assert likelihood.deviance(t, nu, np.inf) == pytest.approx(nu * (np.exp(t) - 1 - t))
    # a very large ensemble approaches it
    assert likelihood.deviance(t, nu, 1e9) == pytest.approx(nu * (np.exp(t) - 1 - t), rel=1e-6, abs=1e-9)


def test_log_likelihood_prefers_the_true_spectrum():
    rng = np.random.default_rng(3)
    nu = 16
    S = np.geomspace(1.0, 100.0, 200)
    Y = S * rng.chisquare(nu, S.size) / nu
    ll_true = likelihood.log_likelihood(Y, S, nu)
    assert ll_true > likelihood.log_likelihood(Y, 1.3 * S, nu)
    assert ll_true > likelihood.log_likelihood(Y, S / 1.3, nu)


@pytest.mark.parametrize("nu,mu", [(14.0, 28.0), (28.0, 56.0), (28.0, np.inf)])
def test_under_the_model_deviance_residuals_are_near_standard_normal_and_the_sum_near_chi2(nu, mu):
    rng = np.random.default_rng(int(nu))
    n_bins, n_rep = 400, 400
    S = np.geomspace(1e-3, 1e2, n_bins)
    Y = S * rng.chisquare(nu, (n_rep, n_bins)) / nu
    X = S if np.isinf(mu) else S * rng.chisquare(mu, (n_rep, n_bins)) / mu
    d = likelihood.deviance_residuals(likelihood.log_ratio(Y, X), nu, mu)
    # deviance residuals carry a small negative bias, at most about -(1/3) sqrt(2 / nu) (as for gamma data)
    assert -0.4 * np.sqrt(2.0 / nu) < d.mean() < 0.0
    assert d.var() == pytest.approx(1.0, abs=0.05)
    # the sum over bins behaves as chi2 with n_bins dof (Bartlett's correction ~ 1 + 1/(3 nu))
    total = (d**2).sum(axis=1)
    assert total.mean() == pytest.approx(n_bins, rel=0.06)
    assert total.std() == pytest.approx(np.sqrt(2 * n_bins), rel=0.2)


@pytest.mark.parametrize("nu,mu", [(14.0, 28.0), (28.0, np.inf)])
def test_the_maximum_likelihood_level_of_a_model_that_is_right_is_unbiased(nu, mu):
    """Fitting a common level c (model x e^c) by least squares on the deviance residuals recovers c = 0:
    the residuals' bias does not bias the fit, because Σ d² is −2 ln L."""
    from scipy import optimize

    rng = np.random.default_rng(7)
    S = np.geomspace(1.0, 1e3, 300)
    fits = []
    for _ in range(200):
        Y = S * rng.chisquare(nu, S.size) / nu
        X = S if np.isinf(mu) else S * rng.chisquare(mu, S.size) / mu
        t = likelihood.log_ratio(Y, X)
        fits.append(optimize.minimize_scalar(lambda c, t=t: likelihood.deviance(t - c, nu, mu).sum(),
                                             bounds=(-1, 1), method="bounded").x)
    fits = np.array(fits)
    se = fits.std() / np.sqrt(fits.size)
    assert abs(fits.mean()) < 4 * se
    # and its spread is the Cramer-Rao one for 300 bins: var(c) = 2 (1/nu + 1/mu) / 300
    assert fits.std() == pytest.approx(np.sqrt(2 * (1 / nu + 1 / mu) / S.size), rel=0.2)


def test_bin_correlation_matrix_is_the_banded_toeplitz_of_the_window_correlation():
    r = np.array([1.0, 4 / 9, 1 / 36, 0.0])
    R = likelihood.bin_correlation_matrix(5, r)
    assert R.shape == (5, 5) and np.allclose(R, R.T)
    assert R[0, 1] == pytest.approx(4 / 9) and R[1, 3] == pytest.approx(1 / 36) and R[0, 4] == 0.0
    assert np.all(np.linalg.eigvalsh(R) > 0)


@pytest.mark.parametrize("nu,mu", [(13.4, 9.6), (28.0, np.inf)])
def test_the_residuals_tail_level_is_scipys_F_quantile_and_heavier_than_a_gaussians(nu, mu):
    """The level ``measured − model`` exceeds with probability p is 10·log10 of F(ν, μ)'s upper
    quantile (scipy's, an independent implementation; χ²_ν/ν for μ = ∞).  Against a model ensemble
    of few dof it lies above the Gaussian's of the same sd (the ensemble's chance notches), which
    is why the line searches draw their null from it; against an exact model, below."""
    from drillrig.comparison import metrics

    p = np.array([0.05, 0.01, 0.00135])
    expected = 10 * np.log10(stats.chi2.isf(p, nu) / nu if np.isinf(mu) else stats.f.isf(p, nu, mu))
    got = likelihood.log_ratio_isf_db(p, nu, mu)
    assert got == pytest.approx(expected, rel=1e-9)
    sd = np.hypot(metrics.db_std(nu), metrics.db_std(mu))
    gaussian = stats.norm.isf(p[-1]) * sd
    assert got[-1] > 1.04 * gaussian if np.isfinite(mu) else got[-1] < 0.97 * gaussian


@pytest.mark.parametrize("nu,mu", [(13.4, 9.6), (28.0, np.inf)])
def test_the_residual_drawn_from_normals_is_the_ratio_of_two_welch_estimates(nu, mu):
    """Drawn from standard normals (a Gaussian copula), ``measured − model`` has the distribution of
    10·log10 of χ²_ν/ν over χ²_μ/μ drawn directly (Kolmogorov–Smirnov against scipy's F), and
    normals correlated across bins give residuals correlated across bins."""
    rng = np.random.default_rng(7)
    g = rng.standard_normal((2, 200_000))
    d = likelihood.log_ratio_noise_db(g[0], g[1], nu, mu)
    cdf = (lambda x: stats.chi2.cdf(nu * 10 ** (x / 10), nu)) if np.isinf(mu) else \
        (lambda x: stats.f.cdf(10 ** (x / 10), nu, mu))
    assert stats.kstest(d, cdf).pvalue > 0.01
    rho = 0.6
    a = rng.standard_normal((2, 200_000))
    b = rho * a + np.sqrt(1 - rho**2) * rng.standard_normal((2, 200_000))    # the next bin
    da = likelihood.log_ratio_noise_db(a[0], a[1], nu, mu)
    db = likelihood.log_ratio_noise_db(b[0], b[1], nu, mu)
    assert 0.5 < np.corrcoef(da, db)[0, 1] < 0.62
