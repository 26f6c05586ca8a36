"""The reference diagnosis: the engine of ``diagnose RUN…`` with statements as its units and a
Gaussian likelihood.  The joint refit against an independent solver, the family-wise
false-positive rate on Gaussian null data (Monte Carlo), confirmation by the simulated model, a
planted effect found, the record and the CLI."""
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import least_squares

from drillrig.comparison import effect_test, likelihood


def _baseline(J, z):
    return effect_test.Baseline(np.asarray(z, float), np.asarray(J, float), likelihood.Gaussian())


def test_the_joint_baseline_refit_is_the_regularised_least_squares_solution():
    """For standardised errors the engine's Newton refit is exact in one step: ``min |a + J δ|² + |z + δ|²``
    with ``a`` the model − data residuals."""
    rng = np.random.default_rng(1)
    J, z, a = rng.normal(size=(9, 3)), np.array([0.3, -0.2, 0.1]), rng.normal(size=9) * 0.3
    q, delta, per_unit = effect_test.refit(np.zeros(9), a, _baseline(J, z), np.ones(9, bool))
    # the stacked linear system solved directly (least_squares with its finite-difference Jacobian
    # stops ~1e-8 from this optimum, too coarse to compare with)
    exact = np.linalg.lstsq(np.vstack([J, np.eye(3)]), -np.concatenate([a, z]), rcond=None)[0]
    assert delta == pytest.approx(exact, abs=1e-8)          # (the refit carries a 1e-9 ridge)
    assert q == pytest.approx(np.sum((a + J @ exact) ** 2) + np.sum((z + exact) ** 2), rel=1e-8)
    assert per_unit == pytest.approx((a + J @ exact) ** 2, rel=1e-7)
    sol = least_squares(lambda d: np.concatenate([a + J @ d, z + d]), np.zeros(3))
    assert q == pytest.approx(2 * sol.cost, rel=1e-8)          # and an iterative solver agrees on the minimum
    # fitted on some statements only: the left-out one does not pull the refit
    fit = np.arange(9) != 4
    _, d_out, _ = effect_test.refit(np.zeros(9), a, _baseline(J, z), fit)
    exact_out = np.linalg.lstsq(np.vstack([J[fit], np.eye(3)]), -np.concatenate([a[fit], z]), rcond=None)[0]
    assert d_out == pytest.approx(exact_out, abs=1e-8)


def test_the_largest_statistic_threshold_holds_the_family_wise_false_positive_rate():
    """Null references: the calibrated baseline's own curve plus standardised Gaussian errors (no
    effect is real).  Three candidates' curves; the threshold from 1000 null data sets, the
    false-positive rate over 1000 fresh ones: 5 % within its Monte Carlo error.  A planted effect
    clears it."""
    rng = np.random.default_rng(7)
    n, p = 12, 2
    base = _baseline(rng.normal(size=(n, p)) * 0.5, np.zeros(p))
    x0 = rng.normal(size=n)                     # the baseline's (standardised) curve
    shapes = [rng.normal(size=n) for _ in range(3)]
    grids = [effect_test.Grid(f"c{i}", np.array([0.0, 0.5, 1.0, 2.0]), np.stack([x0 + f * sh for f in (0, .5, 1, 2)]),
                              0) for i, sh in enumerate(shapes)]
    thr = effect_test.threshold(effect_test.null_gains(x0 + rng.normal(size=(1000, n)), base, grids, x0), 0.05)

    def largest(ys):
        bf = effect_test.baseline_fit(ys, base, x0)
        return np.max([thr.statistic(effect_test.fit_candidate(ys, base, g, bf)) for g in grids], axis=0)

    rate = np.mean(largest(x0 + rng.normal(size=(1000, n))) > thr.value)
    assert abs(rate - 0.05) < 3 * np.sqrt(0.05 * 0.95 / 1000)
    planted = x0 + 1.5 * shapes[1] + rng.normal(size=n)
    bf = effect_test.baseline_fit(planted[None], base, x0)
    fits = {g.name: effect_test.fit_candidate(planted[None], base, g, bf) for g in grids}
    assert thr.statistic(fits["c1"])[0] > thr.value
    assert fits["c1"].value[0] == pytest.approx(1.5, abs=0.5)


def test_null_references_carry_the_statements_joint_error():
    """ReferenceTarget.replicate_covariance: one run's spread (scaled to the measured run's length,
    correlated where statements share runs) plus the model mean's and the reading's error; null
    data drawn with it reproduce it."""
    from drillrig.reference.target import ReferenceTarget

    ref = _reference({"ru_accel_z": 3.0}, {"ru_accel_z": 2.0})
    spread = SimpleNamespace(ids=["depth", "level", "deep"], sigma_single=lambda i: {"depth": 4.0, "level": 0.5,
                                                                                      "deep": 0.4}[i],
                             correlation=np.array([[1.0, 0.6, -0.3], [0.6, 1.0, 0.2], [-0.3, 0.2, 1.0]]))
    t = ReferenceTarget(ref.subset(set="calibration"), max_duration_s=8.0, spread=spread)
    cov = t.replicate_covariance(2)
    scale = [t.run_scale(st) for st in t.reference]
    sd = np.array([4.0 * scale[0], 0.5 * scale[1]])
    reading = np.array([0.5, 0.01]) / np.sqrt(3.0)
    expected = np.outer(sd, sd) * np.array([[1.0, 0.6], [0.6, 1.0]]) + np.diag(np.array([16.0, 0.25]) / 2
                                                                               + reading ** 2)
    np.testing.assert_allclose(cov, expected, rtol=1e-12)
    assert t.unit_labels == ["depth", "level"] and t.observed().tolist() == [0.0, 0.0]
    np.testing.assert_allclose(t.unit_error(np.array([1.0, -2.0]), t.observed()), [1.0, 2.0])


def _reference(var25: dict, var50: dict, duration_s: float = 24):
    from drillrig.reference.schema import load_reference

    at = {"speed_mps": 3.3, "pressure_kpa": 5500, "depth_mm": 25}
    q = {"measure": "variance", "signal": "ru_accel_z"}
    v25, v50 = var25["ru_accel_z"], var50["ru_accel_z"]
    return load_reference({
        "schema": "drillrig.reference", "version": 1, "name": "planted",
        "runs": [{"match": {"speed_mps": 3.3}, "duration_s": duration_s}],
        "statements": [
            {"id": "depth", "group": "g", "section": "t", "quote": "q", "set": "calibration", "kind": "ratio",
             "quantity": q, "from": at, "to": {"depth_mm": 50}, "value": float(100 * (v50 / v25 - 1)),
             "tolerance": 0.5, "units": "%"},
            {"id": "level", "group": "g", "section": "t", "quote": "q", "set": "calibration", "kind": "value",
             "quantity": q, "at": at, "value": float(v25), "tolerance": 0.01, "units": "m^2/s^4"},
            {"id": "deep", "group": "g", "section": "t", "quote": "q", "kind": "value", "quantity": q,
             "at": {**at, "depth_mm": 50}, "value": float(v50), "tolerance": 0.01, "units": "m^2/s^4"}]})


def test_a_planted_effect_is_ranked_first_on_a_reference_made_with_it():
    """'Measured': the model with strong opener_soil_damping (three 8 s runs per condition on seeds
    the diagnosis never uses); the calibration statements are the row-unit variance's depth change
    and level at 3.3 m/s.  The planted effect beats residue clumps, with a baseline refit of the
    link damping, and its fitted model is judged on a held-out statement."""
    from drillrig.diagnosis.reference import diagnose_reference
    from drillrig.simulation import Conditions, simulate

    truth = [("opener_soil_damping", {"side_viscosity_ns_per_m3": 2.0e5})]
    var = {d: {"ru_accel_z": np.mean([simulate(Conditions(3.3, 5500, d, 8.0, s), effects=truth)
                                      .processed()["ru_accel_z"].var() for s in (11, 12, 13)])} for d in (25, 50)}
    ref = _reference(var[25], var[50])
    d = diagnose_reference(ref, params=["row_unit.link_viscous_nms_per_rad"],
                           candidates=["opener_soil_damping", "residue_clumps"], seeds=(0, 1), max_duration_s=8.0,
                           spread_seeds=4, n_replicates=500, max_effects=1, workers=0, progress=False)
    best = d.ranking[0]
    assert best.effect == "opener_soil_damping" and best.gain > d.ranking[1].gain
    assert best.value > 0 and "row_unit.link_viscous_nms_per_rad" in best.baseline_values
    assert best.validation_total == 1 and np.isfinite(best.validation_chi2_after)
    assert best.validation_chi2_after < best.validation_chi2_before
    assert 0.0 <= best.p_value <= 1.0 and d.thresholds[0] > 0
    assert "opener_soil_damping" in d.table() and d.round_kinds[0] == "forward"


def test_the_diagnosis_record_round_trips_to_json_and_into_the_report(tmp_path):
    import json

    from drillrig.diagnosis.reference import Candidate, ReferenceDiagnosis
    from drillrig.diagnosis.report import reference_sections

    c = Candidate("loose_soil_depth", "softening_exponent", "", [0.02, 0.2, 2.0], 0.7, {"soil.tilled.n": 0.6},
                  [0.1], 40.0, 12.0, 28.0, p_value=0.001, significant=True, validation_agree_before=60,
                  validation_agree_after=66, validation_total=103, validation_chi2_before=900.0,
                  validation_chi2_after=700.0, confirmed=True, chi2_simulated_before=41.0, chi2_simulated_after=15.0,
                  gain_simulated=26.0)
    mirage = Candidate("velocity_dependent_sinkage", "sinkage_rate_exponent", "", [0.1, 0.3, 0.5], 0.45, {}, [0.2],
                       40.0, 20.0, 20.0, p_value=0.002, significant=True, confirmed=False,
                       chi2_simulated_before=41.0, chi2_simulated_after=900.0, gain_simulated=-859.0)
    off = Candidate("residue_clumps", "clumps_per_m", "1/m", [0.05, 0.5, 5.0], float("nan"), {}, [0.0], 40.0, 40.0,
                    0.0, p_value=1.0)
    d = ReferenceDiagnosis("thesis", "calibrated.yaml", [[c, mirage, off]], [9.5], [c.effect_spec], 0.05, 500, (0, 1),
                           40.0)
    data = json.loads(json.dumps(d.to_json(), allow_nan=False))
    assert data["ranking"][0]["effect"] == "loose_soil_depth" and data["ranking"][2]["value"] is None
    assert data["selected"] == [["loose_soil_depth", {"softening_exponent": 0.7}]]
    page = "\n".join(reference_sections(data))
    assert "loose_soil_depth" in page and "threshold 9.50" in page and "60 → 66 / 103" in page
    assert "SIGNIFICANT" in d.table() and "off" in d.table()
    assert "41 → 15" in page and "NOT confirmed by simulation" in page and "NOT CONFIRMED" in d.table()


def _calibration(chi2, z):
    """What the confirmation reads of a calibration: its deviance and its standardised values."""
    keys = [f"k{i}" for i in range(len(z))]
    return SimpleNamespace(chi2=chi2, z=list(z), keys=keys, priors={k: SimpleNamespace(weight=1.0) for k in keys})


def test_only_a_gain_the_simulated_model_shows_confirms_a_significant_candidate():
    """The statistic rests on a linear interpolation and a first-order refit; the engine takes a
    candidate only when the model recalibrated with it gains what the threshold asks (÷ its
    dispersion), and a candidate the simulation does not confirm gives way to the next one."""
    from drillrig.diagnosis.selection import CandidateResult, Round, confirm_by_simulation, take_winner

    def cand(name, gain, dispersion=1.0):
        return CandidateResult(name, {"p": 1.0}, "p", "", (0.0, 2.0), [0.0, 1.0], 1.0, 0.5, [1.0], [0.5], [1.0],
                               gain, gain, 0.001, True, False, "", {}, dispersion=dispersion)

    without = _calibration(20.0, [0.5])                 # objective 20.25
    with_real, with_mirage = _calibration(8.0, [0.6]), _calibration(19.0, [0.8])
    real = cand("real", 12.0)
    assert confirm_by_simulation(real, without, with_real, 10.0)
    assert real.gain_simulated == pytest.approx(20.25 - 8.36) and real.confirmed is True
    overdispersed = cand("overdispersed", 30.0, dispersion=2.0)      # 11.89 / 2 is short of 10
    assert not confirm_by_simulation(overdispersed, without, with_real, 10.0)

    mirage, later = cand("mirage", 40.0), cand("later", 20.0)
    rnd = Round([], without, [mirage, later], 10.0, [], 100, 0.05)
    fits = {"mirage": with_mirage, "later": with_real}
    taken, recalibrated = take_winner(rnd, lambda c: (None, fits[c.effect]),
                                      lambda c, r: confirm_by_simulation(c, without, r[1], rnd.threshold))
    assert taken is later and recalibrated[1] is with_real and rnd.taken == "later" and rnd.winner is later
    assert mirage.confirmed is False and mirage.gain_simulated == pytest.approx(20.25 - 19.64)
    assert rnd.best is mirage                             # ranked first by the statistic, not taken
    nothing = Round([], without, [cand("mirage", 40.0)], 10.0, [], 100, 0.05)
    assert take_winner(nothing, lambda c: (None, with_mirage),
                       lambda c, r: confirm_by_simulation(c, without, r[1], 10.0)) == (None, None)
    assert nothing.taken is None


def test_the_cli_diagnoses_a_reference_and_writes_json_and_a_page(tmp_path, capsys):
    import json

    import yaml

    from drillrig.cli import main

    at = {"speed_mps": 3.3, "pressure_kpa": 5500, "depth_mm": 25}
    q = {"measure": "variance", "signal": "ru_accel_z"}
    ref = tmp_path / "mine.yaml"
    ref.write_text(yaml.safe_dump({
        "schema": "drillrig.reference", "version": 1, "name": "mine",
        "runs": [{"match": {"speed_mps": 3.3}, "duration_s": 20}],
        "statements": [
            {"id": "depth", "group": "g", "section": "t", "quote": "q", "set": "calibration", "kind": "ratio",
             "quantity": q, "from": at, "to": {"depth_mm": 50}, "value": -30.0, "tolerance": 0.5, "units": "%"},
            {"id": "deep", "group": "g", "section": "t", "quote": "q", "kind": "bound", "term": "level",
             "quantity": q, "at": {**at, "depth_mm": 50}, "upper": 120, "units": "m^2/s^4"}]}))
    code = main(["diagnose", "--reference", str(ref), "--params", "row_unit.link_viscous_nms_per_rad",
                 "--effects", "opener_soil_damping", "--seeds", "1", "--max-duration", "5", "--grid", "2",
                 "--bootstrap", "200", "--max-effects", "1", "--workers", "0", "--no-progress",
                 "--json", str(tmp_path / "d.json"), "--report", str(tmp_path / "rep")])
    printed = capsys.readouterr().out
    assert code == 0 and "opener_soil_damping" in printed and "round 1" in printed
    data = json.loads((tmp_path / "d.json").read_text())
    assert data["schema"] == "drillrig.reference_diagnosis" and data["n_replicates"] == 200
    assert data["ranking"][0]["effect"] == "opener_soil_damping" and data["ranking"][0]["validation_total"] == 1
    assert "opener_soil_damping" in (tmp_path / "rep" / "index.html").read_text()


@pytest.mark.parametrize("argv, message", [
    (["diagnose", "run.h5", "--reference", "thesis"], "one of them"),
    (["diagnose"], "one of them"),
    (["diagnose", "--reference", "thesis", "--with", "residue_clumps"], "apply to run files, not to --reference"),
    (["diagnose", "run.h5", "--measurement", "ground_speed.2.2=0.97"], "--measurement goes with --reference"),
    (["diagnose", "--reference", "thesis", "--measurement", "ground_speed.9.9=0.97"],
     "'ground_speed.9.9' is not an unknown of reference 'thesis'"),
])
def test_reference_diagnose_mistakes_are_one_line_errors(argv, message, capsys):
    from drillrig.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
