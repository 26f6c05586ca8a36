"""A reference as a calibration target: its residuals, its own unknowns (a ground-speed factor per
set speed, an instrument's gain), and references made from model runs with known parameters,
speeds and gains recovered by the calibration within its uncertainty."""
import math

import numpy as np
import pytest

from drillrig.comparison.calibrate import TARGET_KEY, CalibrationTarget, FitProblem, calibrate
from drillrig.comparison.model_pool import ModelPool
from drillrig.reference.measurement import MeasurementParameters
from drillrig.reference.measures import local_peak, to_db
from drillrig.reference.runs import Summariser
from drillrig.reference.schema import load_reference
from drillrig.reference.target import MISSING_SIGMAS, ReferenceTarget
from drillrig.simulation import Conditions, simulate
from drillrig.simulation.parameters import Parameters

from refhelpers import gaussian_psd, reference_tree, statement, summary

AT = {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25}


def test_it_is_a_calibration_target_over_the_references_conditions_and_run_lengths():
    t = ReferenceTarget("thesis", set="calibration", max_duration_s=60)
    assert isinstance(t, CalibrationTarget)
    conds = t.conditions()
    assert len(conds) == 13         # 2.2-4.4 m/s x 2 pressures x 2 depths (Fig. 4.9) and 1.1 m/s for its lines
    assert {c.speed_mps for c in conds} == {1.1, 2.2, 3.3, 4.4}
    assert all(c.duration_s == 60 for c in conds)
    assert "ru_var.depth_5500kpa.4p4" in t.describe()
    assert {"ru_accel_z", "pw_force"} <= set(t.summarise.names)
    assert set(t.priors()) == {"ground_speed.1.1", "ground_speed.2.2", "ground_speed.3.3", "ground_speed.4.4",
                               "gain.pw_force"}


def test_at_its_unknowns_the_target_runs_at_the_ground_speed_and_reads_through_the_gain():
    t = ReferenceTarget("thesis", set="calibration", max_duration_s=60)
    moved = t.at({"ground_speed.2.2": 0.9, "gain.pw_force": 1.5})
    speeds = {c.run_id: c.speed_mps for c in moved.conditions()}
    assert speeds["ref_v2.2_p5500_d25"] == pytest.approx(1.98) and speeds["ref_v3.3_p5500_d25"] == 3.3
    assert t.measurement.values["ground_speed.2.2"] == 1.0                 # the original is not changed
    runs = [[summary(1.0, mean=-2000.0)] * 2 for _ in moved.conditions()]
    ens = moved.ensemble(runs)
    assert ens.ok(t.reference.conditions[0])[0].mean["pw_force"] == pytest.approx(-3000.0)
    assert ens.speed_factors[2.2] == 0.9


def test_residuals_are_the_standardised_errors_times_the_combined_uncertainty():
    ratio = statement()                                                 # -20 ± 0.5 %
    bound = statement(id="b", kind="bound", term="level", value=None, tolerance=None, upper=5.0,
                      units="m^2/s^4", at=AT, **{"from": None, "to": None})
    peak = statement(id="p", kind="value", value=6.25, tolerance=0.125, units="Hz", at=AT,
                     quantity={"measure": "psd_peak_frequency", "signal": "ru_accel_z", "feature": "furrow"},
                     **{"from": None, "to": None})
    pattern = statement(id="n", kind="pattern", term="ratio", value=None, tolerance=None, relation="negative",
                        measurement_sigma=4.0)
    t = ReferenceTarget(load_reference(reference_tree(ratio, bound, peak, pattern)))
    by_condition = {c: i for i, c in enumerate(t.reference.conditions)}
    no_peak = gaussian_psd([(20.0, 1.0, 5.0)])
    runs = [None, None]
    runs[by_condition[t.reference.conditions[0]]] = [summary(10.0, psd=no_peak)] * 3      # 2.2 m/s, 5500 kPa
    runs[by_condition[t.reference.conditions[1]]] = [summary(7.0)] * 3                    # 8275 kPa: -30 %
    r = t.residuals(runs)
    assert list(r.labels) == ["s1", "b", "p", "n"]
    assert r.values[0] == pytest.approx(-10.0) and r.sigma[0] == pytest.approx(0.5 / math.sqrt(3))
    assert r.values[1] == pytest.approx(10.0 - 5.0)                    # 5 above the bound (no uncertainty)
    assert r.normalised[1] > 1e6
    assert r.values[2] == pytest.approx(MISSING_SIGMAS * r.sigma[2])   # no peak where the statement has one
    assert r.values[3] == 0.0 and r.sigma[3] == pytest.approx(4.0)     # a margin of 30 % = 7.5 σ: held
    runs[1] = [summary(9.5)] * 3                                       # -5 %: short of 2 σ = 8 %
    assert t.residuals(runs).normalised[3] == pytest.approx(2 - 5 / 4)
    runs[0] = [summary(4.0)] * 3
    assert t.residuals(runs).values[1] == 0.0                          # inside the bound: no pull


def test_a_point_that_changes_only_a_gain_simulates_nothing_again():
    ref = load_reference({**reference_tree(statement(kind="value", quantity={"measure": "mean", "signal": "pw_force"},
                                                     units="N", value=-3000, tolerance=50, at=AT,
                                                     **{"from": None, "to": None})),
                          "runs": [{"match": {"depth_mm": 25}, "duration_s": 6}],
                          "instruments": {"pw_force": {"gain": 1.0, "prior": {"lo": 0.5, "hi": 2.0, "scale": "log",
                                                                                "reason": "r"}}}})
    target = ReferenceTarget(ref)
    base = Parameters.load(None)
    priors = {f"{TARGET_KEY}{k}": p for k, p in target.priors().items()}
    with ModelPool(workers=0, progress=False) as pool:
        problem = FitProblem(target, base, priors, (0, 1), pool)
        (a,) = problem.residuals([problem.point(np.array([0.0]))])
        n = pool.n_simulations
        (b,) = problem.residuals([problem.point(np.array([1.0]))])
        assert pool.n_simulations == n == 2                            # the same runs, read through another gain
    gain = priors[f"{TARGET_KEY}gain.pw_force"].from_z(1.0)
    assert b.values[0] - a.values[0] == pytest.approx((gain - 1.0) * (a.values[0] + (-3000.0)), rel=1e-9)


def test_a_reference_made_from_model_runs_is_recovered_by_the_calibration():
    """'Measured': the model with link damping 110 N m s/rad (baseline 70), three 10 s runs per
    condition on seeds the calibration never uses, i.e. one 30 s run; the reference states their
    row-unit variances, with the standard error of their mean as the measurement's own spread.
    Calibrating the link damping on seeds 0-2 recovers 110 within its uncertainty, and the
    uncertainty excludes the baseline."""
    truth = 110.0
    statements = []
    for v in (2.2, 4.4):
        var = [simulate(Conditions(v, 5500, 25, 10.0, s), overrides={"row_unit.link_viscous_nms_per_rad": truth})
               .processed()["ru_accel_z"].var() for s in (11, 12, 13)]
        statements.append({"id": f"var_{v:g}", "group": "g", "section": "t", "quote": "made by the model",
                           "set": "calibration", "kind": "value",
                           "quantity": {"measure": "variance", "signal": "ru_accel_z"},
                           "at": {**AT, "speed_mps": v}, "value": float(np.mean(var)), "tolerance": 0.005,
                           "measurement_sigma": float(np.std(var, ddof=1) / math.sqrt(3)), "units": "m^2/s^4"})
    ref = load_reference({"schema": "drillrig.reference", "version": 1, "name": "made",
                          "runs": [{"match": {"depth_mm": 25}, "duration_s": 30}], "statements": statements})
    target = ReferenceTarget(ref, max_duration_s=10.0)
    cal = calibrate(target, ["row_unit.link_viscous_nms_per_rad"], seeds=(0, 1, 2), workers=0, progress=False)
    fitted = cal.params["row_unit.link_viscous_nms_per_rad"]
    sd = cal.uncertainty["row_unit.link_viscous_nms_per_rad"]
    assert abs(fitted - truth) <= 2.0 * sd, (fitted, sd)
    assert abs(70.0 - fitted) > 2.0 * sd
    assert "reference 'made'" in cal.target_description


TRUE_SPEED = {2.2: 0.93, 3.3: 1.07, 4.4: 0.94}       # true / set speed at each set speed
TRUE_GAIN = 1.5


def line_at(runs, window) -> float:
    """Where the row unit's mean PSD over ``runs`` peaks in ``window`` (Hz)."""
    f = runs[0].frequency_hz
    return local_peak(f, to_db(np.mean([r.psd["ru_accel_z"] for r in runs], axis=0)), *window)[0]


def test_ground_speed_factors_per_speed_and_a_gain_are_fitted_jointly_from_lines_of_known_length():
    """'Measured': the model driven 6-7 % slower or faster than the set speed, a different factor at
    each speed, its packer reaction read by a load cell of gain 1.5; three 60 s runs per condition
    on seeds the calibration never uses.  The reference states where the opener-to-packer and
    furrow lines of the row unit lie at each speed (the peaks of the mean PSD, the standard error of
    the jackknife over the three runs as the measurement's spread) and the mean packer force at 2.2 m/s.  With
    the ground-speed and gain priors, calibrate recovers every factor and the gain within its
    uncertainty, each far enough from 1 to be told from it."""
    names = ("ru_accel_z", "pw_force")
    statements = []
    for v, k in TRUE_SPEED.items():
        runs = [Summariser(names)(simulate(Conditions(k * v, 5500, 25, 60.0, s))) for s in (21, 22, 23)]
        # at 4.4 m/s the model's opener-to-packer line is too weak in 60 s runs: the furrow line carries that speed
        for feature, length in (("opener_packer", 0.66), ("furrow", 0.359))[int(v == 4.4):]:
            window = (0.85 * k * v / length, 1.15 * k * v / length)
            loo = np.array([line_at([r for j, r in enumerate(runs) if j != i], window) for i in range(3)])
            statements.append({"id": f"{feature}.{v:g}", "group": "lines", "section": "t", "quote": "made",
                               "set": "calibration", "kind": "value",
                               "quantity": {"measure": "psd_peak_frequency", "signal": "ru_accel_z",
                                            "feature": feature},
                               "at": {**AT, "speed_mps": v}, "value": line_at(runs, window), "tolerance": 0.01,
                               "measurement_sigma": float(np.sqrt(2 / 3 * np.sum((loo - loo.mean()) ** 2))),
                               "units": "Hz"})      # the jackknife over the three runs
        if v == 2.2:
            force = [TRUE_GAIN * r.mean["pw_force"] for r in runs]
            statements.append({"id": "force", "group": "force", "section": "t", "quote": "made", "set": "calibration",
                               "kind": "value", "quantity": {"measure": "mean", "signal": "pw_force"}, "at": AT,
                               "value": float(np.mean(force)), "tolerance": 5.0, "units": "N"})
    assert [s["id"] for s in statements if not math.isfinite(s["value"] + s.get("measurement_sigma", 0))] == []
    ref = load_reference({"schema": "drillrig.reference", "version": 1, "name": "driven",
                          "runs": [{"match": {"depth_mm": 25}, "duration_s": 60}],
                          "ground_speed": {"prior": {"lo": 0.85, "hi": 1.15, "scale": "linear",
                                                     "reason": "set speeds"}},
                          "instruments": {"pw_force": {"gain": 1.0, "prior": {"lo": 0.5, "hi": 2.0, "scale": "log",
                                                                                "reason": "a lever"}}},
                          "statements": statements})
    cal = calibrate(ReferenceTarget(ref), [], seeds=(0, 1), workers=2, progress=False)
    for v, k in TRUE_SPEED.items():
        key = f"{TARGET_KEY}ground_speed.{v:g}"
        fitted, sd = cal.params[key], cal.uncertainty[key]
        assert abs(fitted - k) <= 2 * sd and abs(fitted - 1.0) > 2 * sd, (v, fitted, sd)
    key = f"{TARGET_KEY}gain.pw_force"
    assert abs(cal.params[key] - TRUE_GAIN) <= 2 * cal.uncertainty[key], (cal.params[key], cal.uncertainty[key])
    # the fitted values judge the reference as measured
    meas = MeasurementParameters.make(ref, {k[len(TARGET_KEY):]: v for k, v in cal.params.items()})
    assert meas.speed_factors[3.3] == cal.params[f"{TARGET_KEY}ground_speed.3.3"]
    base, written = Parameters.load(None), cal.parameter_set()     # a target's unknowns are no leaf of the set
    assert all(written[k] == base[k] for k in base.priors()) and "ground_speed" not in written.to_yaml()


def test_the_fit_starts_from_the_lines_frequency_ratio_and_the_least_squares_gain():
    """A furrow line the model puts at 2.2 / 0.36 = 6.11 Hz, measured at 5.5 Hz: the ground speed
    starts at 5.5 / 6.11 = 0.9; a mean force the model gives as -2000 N, measured as -3000 N: the gain
    starts at 1.5."""
    line = statement(id="line", kind="value", value=5.5, tolerance=0.125, units="Hz", at=AT,
                     quantity={"measure": "psd_peak_frequency", "signal": "ru_accel_z", "feature": "furrow"},
                     **{"from": None, "to": None})
    force = statement(id="force", kind="value", value=-3000.0, tolerance=50, units="N", at=AT,
                      quantity={"measure": "mean", "signal": "pw_force"}, **{"from": None, "to": None})
    ref = load_reference({**reference_tree(line, force),
                          "ground_speed": {"prior": {"lo": 0.85, "hi": 1.15, "scale": "linear", "reason": "r"}},
                          "instruments": {"pw_force": {"gain": 1.0, "prior": {"lo": 0.5, "hi": 2.0, "scale": "log",
                                                                                "reason": "r"}}}})
    t = ReferenceTarget(ref)
    lengths = t.lengths["furrow"]
    runs = [[summary(1.0, mean=-2000.0, psd=gaussian_psd([(2.2 / lengths, 1.0, 0.3)]))] * 2]
    start = t.start(runs)
    assert start["ground_speed.2.2"] == pytest.approx(5.5 / (2.2 / lengths), rel=1e-6)
    assert start["gain.pw_force"] == pytest.approx(1.5)
    far = ReferenceTarget(load_reference({**reference_tree(statement(id="line", kind="value", value=4.0,
                                                                     tolerance=0.125, units="Hz", at=AT,
                                                                     quantity=line["quantity"],
                                                                     **{"from": None, "to": None})),
                                          "ground_speed": {"prior": {"lo": 0.85, "hi": 1.15, "scale": "linear",
                                                                     "reason": "r"}}}))
    wide = [[summary(1.0, psd=gaussian_psd([(2.2 / lengths, 1.0, 2.0)]))] * 2]          # found at 6.1, said 4.0
    assert far.start(wide)["ground_speed.2.2"] == 0.85                                  # within the prior
