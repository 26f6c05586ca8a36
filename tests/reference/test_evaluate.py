"""The agreement logic on hand-made references and ensembles whose answers are known."""
import math

import numpy as np
import pytest

from drillrig.processing.spectra import band_power, peak_contribution_difference
from drillrig.reference.measures import local_peak, measure, spread_over_runs, to_db
from drillrig.reference.schema import Quantity, load_reference

from refhelpers import F_HZ, LENGTHS, cond, ensemble, gaussian_psd, reference_tree, statement, summary

A, B = cond(2.2, 5500, 25), cond(2.2, 8275, 25)


def judge(st_changes, runs, **kw):
    st = load_reference(reference_tree(statement(**st_changes))).statements[0]
    return ensemble(runs, **kw).evaluate(st)


def test_a_ratio_of_constant_runs_is_exact_and_judged_against_its_tolerance():
    runs = {A: [summary(10.0)] * 4, B: [summary(8.0)] * 4}
    r = judge({}, runs)
    assert r.model == pytest.approx(-20.0) and r.sigma == 0.0 and r.agree and r.verdict == "agree"
    r = judge({"value": -25}, runs)
    assert not r.agree and r.distance == pytest.approx(4.5)
    r = judge({"value": -20.6}, runs)                   # 0.1 % outside the ±0.5 % of a stated integer
    assert not r.agree and r.distance == pytest.approx(0.1)


def test_the_model_uncertainty_is_the_jackknife_over_seeds():
    a, b = [9.0, 11.0, 10.0, 12.0], [8.0, 8.5, 7.5, 8.0]
    r = judge({}, {A: [summary(x) for x in a], B: [summary(x) for x in b]})
    assert r.model == pytest.approx(100 * (np.mean(b) / np.mean(a) - 1))
    n = len(a)
    loo = [100 * (np.mean(np.delete(b, i)) / np.mean(np.delete(a, i)) - 1) for i in range(n)]
    assert r.sigma_mean == pytest.approx(math.sqrt((n - 1) / n * np.sum((np.array(loo) - np.mean(loo)) ** 2)))
    # for a level the jackknife is the standard error of the mean, s / sqrt(n)
    lvl = judge({"kind": "value", "value": 10, "units": "m^2/s^4", "at": {"speed_mps": 2.2, "pressure_kpa": 5500,
                                                                         "depth_mm": 25}, "from": None, "to": None},
                {A: [summary(x) for x in a]})
    assert lvl.sigma_mean == pytest.approx(np.std(a, ddof=1) / math.sqrt(n))


def test_the_spread_of_one_measured_run_is_the_seed_to_seed_spread_scaled_to_the_measured_length():
    a = [9.0, 11.0, 10.0, 12.0, 8.0, 10.0]
    at = {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25}
    st = {"kind": "value", "value": 10, "units": "m^2/s^4", "at": at, "from": None, "to": None}
    r = judge(st, {A: [summary(x) for x in a]})
    population_sd = np.std(a)                         # one seed drawn at random per draw
    assert r.sigma_run == pytest.approx(population_sd, rel=0.15)
    r4 = judge(st, {A: [summary(x) for x in a]}, durations_s={A: 10.0}, measured_s={A: 40.0})
    assert r4.sigma_run == pytest.approx(r.sigma_run / 2)        # sqrt(10 / 40)
    longer = judge(st, {A: [summary(x) for x in a]}, durations_s={A: 80.0}, measured_s={A: 40.0})
    assert longer.sigma_run == pytest.approx(r.sigma_run)       # longer model runs are not scaled up


def test_distinct_seeds_go_to_runs_that_share_their_terrain():
    # identical-terrain partners: with distinct seeds the difference never vanishes
    a, b = [10.0, 12.0], [10.0, 12.0]
    st = {"kind": "change", "units": "m^2/s^4", "value": 0.0, "tolerance": 0.1}
    same = judge(st, {A: [summary(x) for x in a], B: [summary(x) for x in b]},
                 terrain_groups={A: "t", B: "t"})
    assert same.sigma_run == pytest.approx(2.0 / math.sqrt(1.0 - 1.0 / 200), rel=0.02)   # always ±2, never 0


def test_agreement_allows_k_combined_uncertainties_including_the_measurements_own():
    at = {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25}
    base = {"kind": "value", "value": 1.0, "tolerance": 0.0, "units": "m^2/s^4", "at": at, "from": None, "to": None}
    runs = {A: [summary(1.8)] * 3}
    assert not judge(base, runs).agree
    r = judge({**base, "measurement_sigma": 0.5}, runs)
    assert r.agree and r.verdict == "agree within uncertainty" and r.z == pytest.approx(1.6)
    assert not judge({**base, "measurement_sigma": 0.39}, runs).agree


def test_patterns_are_judged_by_their_margin():
    speeds = (1.1, 2.2, 3.3, 4.4)
    pattern = {"kind": "pattern", "term": "level", "relation": "increasing", "units": "m^2/s^4", "value": None,
               "tolerance": None, "from": None, "to": None, "at": {"pressure_kpa": 5500, "depth_mm": 25},
               "along": {"speed_mps": list(speeds)}}

    def runs_for(values):
        return {cond(v): [summary(x)] * 2 for v, x in zip(speeds, values)}

    r = judge(pattern, runs_for([1, 2, 4, 5]))
    assert r.model == pytest.approx(1.0) and r.agree
    r = judge(pattern, runs_for([1, 3, 2, 5]))
    assert r.model == pytest.approx(-1.0) and not r.agree
    step = {**pattern, "relation": "largest_step", "step": [2.2, 3.3]}
    assert judge(step, runs_for([1, 2, 5, 6])).model == pytest.approx(2.0)
    assert judge(step, runs_for([1, 4, 5, 6])).model == pytest.approx(-2.0)
    largest = {**pattern, "relation": "largest_at", "where": {"speed_mps": 3.3}}
    assert judge(largest, runs_for([1, 2, 7, 5])).model == pytest.approx(2.0)
    smallest = {**pattern, "relation": "smallest_at", "where": {"speed_mps": 1.1}}
    assert judge(smallest, runs_for([1, 2, 7, 5])).model == pytest.approx(1.0)


def test_all_takes_the_worst_combination_and_majority_needs_more_than_half():
    over = [5500, 8275]
    st = {"kind": "pattern", "term": "ratio", "relation": "negative", "value": None,
          "from": {"speed_mps": 2.2, "depth_mm": 25}, "to": {"speed_mps": 3.3},
          "over": {"pressure_kpa": over}}
    runs = {cond(2.2, 5500): [summary(10)] * 2, cond(3.3, 5500): [summary(9)] * 2,       # -10 %
            cond(2.2, 8275): [summary(10)] * 2, cond(3.3, 8275): [summary(12)] * 2}      # +20 %
    r = judge(st, runs)
    assert r.model == pytest.approx(-20.0) and not r.agree
    assert r.detail["margins"] == {"pressure_kpa=5500": pytest.approx(10.0), "pressure_kpa=8275": pytest.approx(-20.0)}
    # majority of two is both; of three, two must hold
    st3 = {**st, "over": {"pressure_kpa": [5500, 8275, 7000]}, "require": "majority"}
    runs3 = {**runs, cond(2.2, 7000): [summary(10)] * 2, cond(3.3, 7000): [summary(8)] * 2}     # -20 %
    assert judge(st3, runs3).model == pytest.approx(10.0)
    runs3[cond(3.3, 7000)] = [summary(11)] * 2                                                  # +10 %
    assert judge(st3, runs3).model == pytest.approx(-10.0)


def test_a_bound_at_each_combination_reports_its_worst_one():
    st = {"kind": "bound", "term": "level", "value": None, "tolerance": 0.0, "upper": 120, "units": "m^2/s^4",
          "from": None, "to": None, "at": {"pressure_kpa": 5500, "depth_mm": 25},
          "over": {"speed_mps": [1.1, 2.2, 3.3]}}
    runs = {cond(1.1): [summary(100)] * 2, cond(2.2): [summary(130)] * 2, cond(3.3): [summary(90)] * 2}
    r = judge(st, runs)
    assert r.model == pytest.approx(10.0) and r.shown == pytest.approx(130.0) and not r.agree
    assert r.detail["worst"] == "speed_mps=2.2"
    runs[cond(2.2)] = [summary(110)] * 2
    assert judge(st, runs).agree
    agg = {**st, "aggregate": "max", "upper": None, "lower": 105}
    assert judge(agg, runs).model == pytest.approx(110.0) and judge(agg, runs).agree


def test_a_statement_about_a_peak_the_model_lacks_disagrees_and_says_why():
    rising = gaussian_psd([(20.0, 1.0, 5.0)])             # no local maximum near 2.2 / 0.36 m = 6.1 Hz
    st = {"kind": "value", "value": 6.25, "tolerance": 0.125, "units": "Hz",
          "quantity": {"measure": "psd_peak_frequency", "signal": "ru_accel_z", "feature": "furrow"},
          "at": {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25}, "from": None, "to": None}
    r = judge(st, {A: [summary(psd=rising)] * 3})
    assert not r.agree and "no local peak" in r.reason
    r = judge(st, {A: [summary(psd=gaussian_psd([(6.2, 1.0, 0.3)]))] * 3})
    assert r.model == pytest.approx(6.2, abs=1e-6) and r.agree


def test_a_failed_model_run_is_reported_with_its_message():
    runs = {A: [None, None], B: [summary(8.0)] * 2}
    r = ensemble(runs, failures={A: ["seed 0: unstable", "seed 1: unstable"]}).evaluate(
        load_reference(reference_tree()).statements[0])
    assert not r.agree and "unstable" in r.reason and "2.2 m/s, 5500 kPa, 25 mm" in r.reason


# ---- the measures themselves, against independent computations ----------------------------
def test_the_parabola_through_three_db_bins_finds_a_gaussian_peak_exactly():
    p = gaussian_psd([(6.1234, 2.0, 0.5)], floor=0.0)
    f, level = local_peak(F_HZ, to_db(p), 5.0, 7.0)
    assert f == pytest.approx(6.1234, abs=1e-9)
    assert level == pytest.approx(10 * math.log10(2.0), abs=1e-9)
    assert all(math.isnan(x) for x in local_peak(F_HZ, to_db(p), 7.0, 9.0))   # only a slope in this window


def test_psd_levels_and_shares_match_the_processing_kernels():
    p = gaussian_psd([(3.3, 1.0, 0.3), (6.1, 0.5, 0.3)])
    s = summary(psd=p)
    c = cond(2.2)
    q = Quantity("psd_level", "ru_accel_z", band_hz=(3.25, 10.5), statistic="power")
    assert measure(q, s, c, LENGTHS) == pytest.approx(10 * math.log10(band_power(F_HZ, p, [(3.25, 10.5)])[0]))
    q = Quantity("psd_level", "ru_accel_z", band_hz=(2.5, 10.0), statistic="mean")
    k = (F_HZ >= 2.5) & (F_HZ <= 10.0)
    assert measure(q, s, c, LENGTHS) == pytest.approx(np.mean(10 * np.log10(p[k])))
    q = Quantity("peak_contribution_difference", "ru_accel_z")
    f_furrow = local_peak(F_HZ, to_db(p), 2.2 / 0.36 * 0.8, 2.2 / 0.36 * 1.2)[0]
    f_op = local_peak(F_HZ, to_db(p), 2.2 / 0.66 * 0.8, 2.2 / 0.66 * 1.2)[0]
    assert f_furrow == pytest.approx(6.1) and f_op == pytest.approx(3.3)
    assert measure(q, s, c, LENGTHS) == pytest.approx(peak_contribution_difference(F_HZ, p, 6.1, 3.3))


def test_the_run_to_run_range_of_three_runs_offset_by_one_db_is_two_db():
    base = gaussian_psd([(5.0, 1.0, 1.0)])
    runs = [summary(psd=base * 10 ** (k / 10)) for k in (0.0, 1.0, 2.0)]
    q = Quantity("run_to_run_range", "ru_accel_z", band_hz=(2.5, 10.0), n_runs=3)
    value, spread, n = spread_over_runs(q, runs)
    assert value == pytest.approx(2.0) and n == 1
    value, spread, n = spread_over_runs(q, runs + [summary(psd=base)])
    assert n == 4 and value == pytest.approx(np.mean([2.0, 2.0, 1.0, 2.0]))


def test_a_fixed_run_spread_replaces_the_per_evaluation_estimates():
    from drillrig.reference.evaluate import RunSpread

    a = [9.0, 11.0, 10.0, 12.0, 8.0, 10.0]
    at = {"speed_mps": 2.2, "pressure_kpa": 5500, "depth_mm": 25}
    level = load_reference(reference_tree(
        statement(id="lvl", kind="value", value=10, units="m^2/s^4", at=at, **{"from": None, "to": None}),
        statement(id="twin", kind="value", value=10, units="m^2/s^4", at=at, **{"from": None, "to": None}),
        statement())).statements
    ens = ensemble({A: [summary(x) for x in a], B: [summary(8.0)] * 6})
    spread = RunSpread.estimate(ens, level, draws=600)
    assert spread.sigma_single("lvl") == pytest.approx(np.std(a), rel=0.1)
    assert spread.correlation[0, 1] == pytest.approx(1.0)        # the same run in every draw
    assert spread.correlation[0, 2] < -0.9                        # the ratio falls as the 5500 kPa variance rises
    r = ensemble({A: [summary(x) for x in a[:2]]}, durations_s={A: 10.0}, measured_s={A: 40.0}).evaluate(
        level[0], spread=spread)
    assert r.sigma_run == pytest.approx(spread.sigma_single("lvl") / 2)          # scaled to the measured length
    assert r.sigma_mean == pytest.approx(spread.sigma_single("lvl") / np.sqrt(2))  # two runs in this ensemble
    again = RunSpread.from_json(spread.to_json())
    assert again.ids == spread.ids and np.allclose(again.sigma_one_run, spread.sigma_one_run)
