"""Calibration of the baseline (comparison.calibrate): recovery, uncertainty, identifiability, CLI.

The fit and its covariance are first checked on an analytic stand-in (a linear-Gaussian model,
whose posterior is known in closed form), then on model data made with a perturbed baseline
(masses and a tire stiffness off by 15-20 %, terrain seeds the calibration never uses).
"""
import json
from dataclasses import dataclass

import numpy as np
import pytest

from drillrig.cli import main
from drillrig.comparison.calibrate import (
    CalibrationTarget,
    FitOptions,
    Residuals,
    calibrate,
    identifiability_warnings,
    posterior_covariance,
    solve,
)
from drillrig.comparison.model_pool import Failure
from drillrig.simulation import Conditions, Parameters, simulate
from drillrig.utils.errors import DrillrigError

TRUTH = {"masses.boom_kg": 1.2, "masses.row_unit_kg": 1.15, "tires.packer.stiffness_n_per_m": 0.85}
SPEEDS = (1.1, 2.2, 3.3, 4.4)


# ------------------------------------------------------------------------------------------
# the fit on an analytic stand-in
# ------------------------------------------------------------------------------------------
class LinearGaussianProblem:
    """r(z) = (A z - y) / sigma, plus the fit's unit prior on z: the posterior is Gaussian with
    precision AᵀA/σ² + I, known in closed form."""

    def __init__(self, A, y, sigma, fail_beyond=np.inf, weights=None):
        self.A, self.y, self.sigma, self.fail_beyond = A, y, sigma, fail_beyond
        self.keys = [f"p{j}" for j in range(A.shape[1])]
        self.weights = np.ones(len(self.keys)) if weights is None else np.asarray(weights, dtype=float)
        self.n_evaluations = 0

    def point(self, z, effects=()):
        return tuple(np.asarray(z, dtype=float))

    def residuals(self, points, desc=""):
        self.n_evaluations += len(points)
        out = []
        for z in points:
            z = np.array(z)
            if np.max(np.abs(z)) > self.fail_beyond:
                out.append(Failure("stand-in", "left its range"))
            else:
                out.append(Residuals(self.A @ z - self.y, np.full(self.y.size, self.sigma)))
        return out

    def jacobian(self, z, r0, step, effects=(), desc=""):
        return self.A / self.sigma, []


def test_the_fit_finds_the_analytic_posterior_mean_and_covariance(rng):
    A = rng.normal(size=(60, 3))
    z_true = np.array([0.8, -0.5, 1.2])
    sigma = 0.3
    y = A @ z_true + sigma * rng.normal(size=60)
    problem = LinearGaussianProblem(A, y, sigma)
    z, r, J, n_eval, failures = solve(problem, np.zeros(3))
    precision = A.T @ A / sigma**2 + np.eye(3)
    mean = np.linalg.solve(precision, A.T @ y / sigma**2)
    cov = posterior_covariance(J, None)
    assert cov == pytest.approx(np.linalg.inv(precision), rel=1e-6)
    assert z == pytest.approx(mean, abs=0.02 * np.sqrt(np.diag(cov).min()))   # within 2 % of a posterior sd
    assert not failures and n_eval < 15


def test_a_flat_parameter_is_not_pulled_to_the_prior_mean(rng):
    """An effect's parameter refitted beside the baseline has weight 0: only its range bounds it."""
    A = rng.normal(size=(30, 2))
    z_true = np.array([0.5, 1.5])
    sigma = 1.0                                      # weak data: a unit prior would pull p1 towards 0
    y = A @ z_true + sigma * rng.normal(size=30)
    w = np.array([1.0, 0.0])
    z, r, J, n_eval, failures = solve(LinearGaussianProblem(A, y, sigma, weights=w), np.zeros(2))
    precision = A.T @ A / sigma**2 + np.diag(w)
    mean = np.linalg.solve(precision, A.T @ y / sigma**2)
    cov = posterior_covariance(J, None, weights=w)
    assert cov == pytest.approx(np.linalg.inv(precision), rel=1e-6)
    assert z == pytest.approx(mean, abs=0.02 * np.sqrt(np.diag(cov).min()))


def test_correlated_residuals_widen_the_covariance_by_the_sandwich():
    J = np.ones((4, 1))
    plain = posterior_covariance(J)[0, 0]                      # 1 / (4 + 1)
    corr = posterior_covariance(J, np.ones((4, 4)))[0, 0]       # fully correlated: 4 copies of one datum
    assert plain == pytest.approx(1 / 5)
    assert corr == pytest.approx((16 + 1) / 25)
    # and a misfit (reduced chi2 = 3) scales it
    assert posterior_covariance(J, None, chi2=3.0 * 3, n_residuals=4)[0, 0] == pytest.approx(3 / 5)


def test_a_point_where_the_model_fails_is_avoided_not_fatal(rng):
    A = rng.normal(size=(40, 2))
    y = A @ np.array([1.5, 0.0])
    problem = LinearGaussianProblem(A, y, 0.1, fail_beyond=1.0)
    z, r, J, n_eval, failures = solve(problem, np.zeros(2))
    assert np.max(np.abs(z)) <= 1.0 and failures and "left its range" in failures[0]


def test_identifiability_warnings_name_the_unpinned_parameter_the_pair_and_the_bound():
    cov = np.array([[0.04, 0.0, 0.0], [0.0, 0.04, 0.038], [0.0, 0.038, 0.04]])
    cov[0, 0] = 0.81                                     # posterior sd 0.9 of the prior's
    w = identifiability_warnings(["a", "b", "c"], np.array([0.0, 1.99, 0.0]), cov)
    assert any("cannot pin down a" in x for x in w)
    assert any("b and c trade off" in x and "+0.95" in x for x in w)
    assert any("b is at the upper bound" in x for x in w)
    assert not any("pin down b" in x or "pin down c" in x for x in w)
    # pinned at a bound and unidentified: the bound holds it, it does not stay near its prior
    (at_bound,) = [x for x in identifiability_warnings(["d"], np.array([-2.0]), np.array([[2.9]])) if "pin down" in x]
    assert "the bound holds it" in at_bound and "near its prior" not in at_bound


def test_residuals_must_come_with_positive_uncertainties():
    with pytest.raises(DrillrigError, match="> 0"):
        Residuals(np.ones(3), np.array([1.0, 0.0, 1.0]))
    with pytest.raises(DrillrigError, match="3 values but 2"):
        Residuals(np.ones(3), np.ones(2))


# ------------------------------------------------------------------------------------------
# on model data with a perturbed baseline
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def perturbed_runs(tmp_path_factory):
    """Four processed model runs (1.1-4.4 m/s) of a baseline whose masses and packer stiffness are off."""
    base = Parameters.load(None)
    over = {k: base[k] * f for k, f in TRUTH.items()}
    out = tmp_path_factory.mktemp("perturbed")
    paths = []
    for i, v in enumerate(SPEEDS):
        res = simulate(Conditions(v, 5500.0, 25.0, 14.0, 7100 + i, run_id=f"pert_{i}"), overrides=over)
        paths.append(res.write(out / f"pert_{i}.h5"))
    return paths, over


@pytest.fixture(scope="session")
def perturbed_calibration(perturbed_runs):
    paths, _ = perturbed_runs
    return calibrate(paths, list(TRUTH), seeds=(0, 1), workers=2, max_duration_s=14.0, progress=False)


@pytest.mark.slow
def test_calibration_recovers_a_perturbed_baseline_within_its_uncertainty(perturbed_runs, perturbed_calibration):
    _, truth = perturbed_runs
    c = perturbed_calibration
    base = Parameters.load(None)
    for k, v in truth.items():
        assert abs(c.params[k] - v) < 3.0 * c.uncertainty[k], c.table()
        assert abs(c.params[k] - v) < abs(base[k] - v), c.table()      # closer to the truth than the start
        assert 0 < c.uncertainty[k] < 0.5 * abs(base[k] - v)
    assert c.chi2 < 0.8 * c.chi2_start
    assert 0.7 < c.reduced_chi2 < 1.5
    assert c.correlation.shape == (3, 3) and np.allclose(np.diag(c.correlation), 1.0)


@pytest.mark.slow
def test_the_calibrated_set_is_a_parameter_set_with_the_fitted_values_and_their_provenance(perturbed_calibration,
                                                                                           tmp_path):
    c = perturbed_calibration
    path = c.write(tmp_path / "cal.yaml")
    loaded = Parameters.load(path)
    for k, v in c.params.items():
        assert loaded[k] == pytest.approx(v, rel=1e-5)
        assert loaded.leaf(k)["source"].startswith("calibrated") and "±" in loaded.leaf(k)["source"]
        assert loaded.priors()[k] == c.priors[k]                     # the prior stays: recalibration is stable
    assert "fitted to 4 runs" in path.read_text().splitlines()[3]
    # the JSON record has the fitted values, the uncertainty and the warnings
    d = json.loads(c.write_json(tmp_path / "cal.json").read_text())
    assert d["params"] == pytest.approx(c.params) and set(d["uncertainty"]) == set(TRUTH)
    assert isinstance(d["warnings"], list) and d["n_residuals"] == c.n_residuals


@dataclass(frozen=True)
class BounceCentroid:
    """The boom-acceleration PSD's centroid over 2-5 Hz (the boom bounce), Hz: one number per simulation."""

    def __call__(self, result) -> float:
        from drillrig.processing.spectra import welch_psd

        f, p = welch_psd(result.processed()["boom_accel_z"], 100.0, 0.25)
        m = (f >= 2.0) & (f < 5.0)
        return float((f[m] * p[m]).sum() / p[m].sum())


class BounceTarget:
    """A reference of summary measurements (as the thesis' is): the bounce centroid at three speeds."""

    summarise = BounceCentroid()

    def __init__(self, measured_hz):
        self.measured_hz = np.asarray(measured_hz)

    def describe(self) -> str:
        return "boom bounce centroid at 1.1, 2.2, 3.3 m/s"

    def conditions(self):
        return [Conditions(v, 5500.0, 25.0, 12.0, 0) for v in SPEEDS[:3]]

    def residuals(self, summaries) -> Residuals:
        s = np.array(summaries, dtype=float)                 # (conditions, seeds)
        sd = np.maximum(s.std(axis=1, ddof=1), 0.01)
        return Residuals(s.mean(axis=1) - self.measured_hz, sd * np.sqrt(1 + 1 / s.shape[1]))


@pytest.mark.slow
def test_a_summary_target_that_sees_one_combination_warns_that_the_pair_trades_off():
    """Heavier boom and stiffer walking-axle tires give the same bounce frequency: the centroid
    fixes sqrt(k/m), not k and m."""
    base = Parameters.load(None)
    over = {"masses.boom_kg": base["masses.boom_kg"] * 1.15}
    measured = [BounceCentroid()(simulate(c.__class__(c.speed_mps, c.pressure_kpa, c.depth_mm, c.duration_s, 7200 + i),
                                          overrides=over))
                for i, c in enumerate(BounceTarget([0, 0, 0]).conditions())]
    target = BounceTarget(measured)
    assert isinstance(target, CalibrationTarget)
    keys = ["masses.boom_kg", "tires.walking_axle.stiffness_n_per_m"]
    c = calibrate(target, keys, seeds=(0, 1), workers=2, progress=False, options=FitOptions(step=0.3))
    assert c.correlation.loc[keys[0], keys[1]] > 0.9, c.table()
    assert any("masses.boom_kg and tires.walking_axle.stiffness_n_per_m trade off" in w for w in c.warnings), c.table()


def test_the_api_takes_one_parameter_name_and_a_seed_count_as_the_command_line_does():
    target = BounceTarget([3.0, 3.0, 3.0])
    with pytest.raises(DrillrigError, match="calibrate: params .*'nosuch' names no parameter"):
        calibrate(target, "nosuch", workers=1, progress=False)
    with pytest.raises(DrillrigError, match="calibrate: seeds: expected a count of seeds"):
        calibrate(target, "masses.boom_kg", seeds=0, workers=1, progress=False)
    c = calibrate(target, "masses.boom_kg", seeds=2, workers=1, progress=False, options=FitOptions(step=0.3))
    assert c.keys == ["masses.boom_kg"] and tuple(c.seeds) == (0, 1)


def test_options_for_runs_are_refused_for_a_protocol_target():
    with pytest.raises(DrillrigError, match="max_duration_s"):
        calibrate(BounceTarget([3.0, 3.0, 3.0]), ["masses.boom_kg"], max_duration_s=5.0, workers=1, progress=False)


@pytest.mark.slow
def test_the_command_fits_named_parameters_and_writes_the_set(perturbed_runs, tmp_path, capsys):
    paths, truth = perturbed_runs
    out, js = tmp_path / "cal.yaml", tmp_path / "cal.json"
    assert main(["calibrate", *map(str, paths), "--params", "masses.boom_kg", "--seeds", "1",
                 "--max-duration", "12", "--workers", "2", "--no-progress", "--out", str(out),
                 "--json", str(js)]) == 0
    text = capsys.readouterr().out
    assert "masses.boom_kg" in text and "fitted" in text and "warnings:" in text
    fitted = json.loads(js.read_text())["params"]["masses.boom_kg"]
    assert Parameters.load(out)["masses.boom_kg"] == pytest.approx(fitted, rel=1e-5)
    assert abs(fitted - truth["masses.boom_kg"]) < abs(2450.0 - truth["masses.boom_kg"]) / 2


def test_the_command_names_a_parameter_without_a_prior(capsys):
    assert main(["calibrate", "x.h5", "--params", "masses.tail_wheel_kg"]) == 2
    err = capsys.readouterr().err
    assert "masses.tail_wheel_kg" in err and "masses.boom_kg" in err and "Traceback" not in err
