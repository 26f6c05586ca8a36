"""A reference as a calibration target: its residuals, and a reference made from model runs with
known parameters recovered by the calibration within its uncertainty."""
import math

import numpy as np
import pytest

from drillrig.comparison.calibrate import CalibrationTarget, calibrate
from drillrig.reference.schema import load_reference
from drillrig.reference.target import MISSING_SIGMAS, ReferenceTarget
from drillrig.simulation import Conditions, simulate

from refhelpers import gaussian_psd, reference_tree, statement, summary

AT = {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25}


def test_it_is_a_calibration_target_over_the_references_conditions_and_run_lengths():
    t = ReferenceTarget("thesis", set="calibration", max_duration_s=60)
    assert isinstance(t, CalibrationTarget)
    conds = t.conditions()
    assert len(conds) == 12                                  # 2.2-4.4 m/s x 2 pressures x 2 depths (Fig. 4.9)
    assert {c.speed_mps for c in conds} == {2.2, 3.3, 4.4}
    assert all(c.duration_s == 60 for c in conds)
    assert "ru_var.depth_5500kpa.4p4" in t.describe()
    assert {"ru_accel_z", "pw_force"} <= set(t.summarise.names)


def test_residuals_are_model_minus_measured_with_the_combined_uncertainty():
    ratio = statement()                                                 # -20 ± 0.5 %
    bound = statement(id="b", kind="bound", term="level", value=None, tolerance=None, upper=5.0,
                      units="m^2/s^4", at=AT, **{"from": None, "to": None})
    peak = statement(id="p", kind="value", value=6.25, tolerance=0.125, units="Hz", at=AT,
                     quantity={"measure": "psd_peak_frequency", "signal": "ru_accel_z", "feature": "furrow"},
                     **{"from": None, "to": None})
    t = ReferenceTarget(load_reference(reference_tree(ratio, bound, peak)))
    by_condition = {c: i for i, c in enumerate(t.reference.conditions)}
    no_peak = gaussian_psd([(20.0, 1.0, 5.0)])
    runs = [None, None]
    runs[by_condition[t.reference.conditions[0]]] = [summary(10.0, psd=no_peak)] * 3      # 2.2 m/s, 5500 kPa
    runs[by_condition[t.reference.conditions[1]]] = [summary(7.0)] * 3                    # 8275 kPa: -30 %
    r = t.residuals(runs)
    assert list(r.labels) == ["s1", "b", "p"]
    assert r.values[0] == pytest.approx(-10.0) and r.sigma[0] == pytest.approx(0.5 / math.sqrt(3))
    assert r.values[1] == pytest.approx(10.0 - 5.0)                    # 5 above the bound
    assert r.values[2] == pytest.approx(MISSING_SIGMAS * r.sigma[2])   # no peak where the statement has one
    runs[0] = [summary(4.0)] * 3
    assert t.residuals(runs).values[1] == 0.0                          # inside the bound: no pull


def test_a_reference_made_from_model_runs_is_recovered_by_the_calibration():
    """'Measured': the model with link damping 110 N m s/rad (baseline 70), three 10 s runs per
    condition on seeds the calibration never uses, i.e. one 30 s run; the reference states their
    row-unit variances.  Calibrating the link damping on seeds 0-2 recovers 110 within its
    uncertainty, and the uncertainty excludes the baseline."""
    truth = 110.0
    statements = []
    for v in (2.2, 4.4):
        var = np.mean([simulate(Conditions(v, 5500, 25, 10.0, s), overrides={"row_unit.link_viscous_nms_per_rad":
                                                                             truth}).processed()["ru_accel_z"].var()
                       for s in (11, 12, 13)])
        statements.append({"id": f"var_{v:g}", "group": "g", "section": "t", "quote": "made by the model",
                           "set": "calibration", "kind": "value",
                           "quantity": {"measure": "variance", "signal": "ru_accel_z"},
                           "at": {**AT, "speed_mps": v}, "value": float(var), "tolerance": 0.005,
                           "units": "m^2/s^4"})
    ref = load_reference({"schema": "drillrig.reference", "version": 1, "name": "made",
                          "runs": [{"match": {"depth_mm": 25}, "duration_s": 30}], "statements": statements})
    target = ReferenceTarget(ref, max_duration_s=10.0)
    cal = calibrate(target, ["row_unit.link_viscous_nms_per_rad"], seeds=(0, 1, 2), workers=0, progress=False)
    fitted = cal.params["row_unit.link_viscous_nms_per_rad"]
    sd = cal.uncertainty["row_unit.link_viscous_nms_per_rad"]
    assert abs(fitted - truth) <= 2.0 * sd, (fitted, sd)
    assert abs(70.0 - fitted) > 2.0 * sd
    assert "reference 'made'" in cal.target_description
