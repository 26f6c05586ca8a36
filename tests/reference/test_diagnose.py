"""The reference diagnosis: the linearised joint refit against an independent solver, the
measured threshold's false-positive rate on null data (Monte Carlo), a planted effect found."""
import numpy as np
import pytest
from scipy.optimize import least_squares

from drillrig.reference.diagnose import _value_at, candidate_grid, fit_curves, interpolate, refit_objective


def test_the_joint_baseline_refit_is_the_regularised_least_squares_solution():
    rng = np.random.default_rng(1)
    J, z, a = rng.normal(size=(9, 3)), np.array([0.3, -0.2, 0.1]), rng.normal(size=9)
    q, delta = refit_objective(a, J, z)
    sol = least_squares(lambda d: np.concatenate([a + J @ d, z + d]), np.zeros(3))
    assert delta == pytest.approx(sol.x, abs=1e-8)
    assert q == pytest.approx(2 * sol.cost, rel=1e-10)
    # broadcast over leading axes (replicates x grid points)
    qs, _ = refit_objective(np.stack([a, 2 * a])[:, None, :], J, z)
    assert qs.shape == (2, 1) and qs[0, 0] == pytest.approx(q)


def test_a_candidate_curve_is_fitted_at_its_minimum_and_gains_what_the_baseline_cannot_absorb():
    n = 8
    J = np.zeros((n, 1))
    J[0, 0] = 1.0                                  # the baseline can only move residual 0
    effect = np.linspace(1.0, 2.0, n)              # the misfit the effect removes
    r0 = effect + np.r_[0.5, np.zeros(n - 1)]      # plus a misfit only the baseline can take up
    curves = np.vstack([r0 - f * effect for f in (0.0, 0.5, 1.0, 1.5)])   # grid: off, 3 strengths
    u, q_off, q_best = fit_curves(curves, J, np.zeros(1))
    assert u[0] == pytest.approx(2.0, abs=1 / 16)  # full strength: the third grid point
    assert q_off[0] - q_best[0] > 10
    assert _value_at([1.0, 2.0, 4.0], 2.0) == pytest.approx(2.0)
    assert _value_at([1.0, 2.0, 4.0], 0.5) == pytest.approx(0.5)       # between off and the first value
    assert np.isnan(_value_at([1.0, 2.0, 4.0], 0.0))
    np.testing.assert_allclose(interpolate(curves, np.array([1.5]))[0], r0 - 0.75 * effect)


def test_the_largest_gain_threshold_holds_the_family_wise_false_positive_rate():
    """Null data: the calibrated baseline's own scatter (no effect is real).  Three candidates'
    residual curves; the threshold from 2000 replicates, the false-positive rate over 2000 fresh
    null data sets: 5 % within its Monte Carlo error."""
    rng = np.random.default_rng(7)
    n, p = 10, 2
    J = rng.normal(size=(n, p)) * 0.5
    z = np.zeros(p)
    shapes = [rng.normal(size=n) for _ in range(3)]
    curves = [np.vstack([np.zeros(n)] + [s * f for f in (0.5, 1.0, 2.0)]) for s in shapes]

    def largest_gain(noise):
        gains = []
        for c in curves:
            _, q_off, q_best = fit_curves(c, J, z, noise)
            gains.append(q_off - q_best)
        return np.max(gains, axis=0)

    threshold = np.quantile(largest_gain(rng.normal(size=(2000, n))), 0.95)
    fresh = largest_gain(rng.normal(size=(2000, n)))
    rate = np.mean(fresh > threshold)
    assert abs(rate - 0.05) < 3 * np.sqrt(0.05 * 0.95 / 2000)
    # a planted effect (the second candidate's shape at full strength in the data) clears it
    data = shapes[1] + 0.3 * rng.normal(size=n)
    _, q_off, q_best = fit_curves(np.vstack([np.zeros(n)] + [s * f for f in (0.5, 1.0, 2.0)
                                                              for s in [shapes[1]]]) - data, J, z)
    assert q_off[0] - q_best[0] > threshold


def test_candidate_grids_start_after_off_and_span_the_range():
    main, units, values = candidate_grid("opener_soil_damping")
    assert main == "side_viscosity_ns_per_m3" and values[-1] == pytest.approx(3.0e5) and all(v > 0 for v in values)
    main, _, values = candidate_grid("furrow_soil_strength")
    assert min(values) < 0 < max(values) and 0.0 not in values                    # both sides of "off"
