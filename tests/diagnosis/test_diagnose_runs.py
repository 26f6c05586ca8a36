"""drillrig diagnose (diagnosis.runs): calibrated baseline, candidate fits, measured threshold,
forward selection, failed runs, JSON/HTML — on field-like datasets the diagnosis was not made from.

The datasets are the simulator with effects switched on (or an input outside the library), on a
baseline whose masses, tires, soil and damping are off by up to ±10 % (``hidden_data.draw_nuisance``;
for the two-effect set, only the two parameters the test calibrates, by 8-10 %),
played back as field-like raw runs (calibration errors, sensor noise, ramps) on terrain seeds the
diagnosis never uses; the truth is read only to check the answer.  Simulation-heavy: short windows,
one model seed, a small bootstrap, a few calibrated parameters and candidate subsets; one
diagnosis per dataset, shared by its tests.
"""
import json

import h5py
import numpy as np
import pytest

from drillrig.cli import main
from drillrig.comparison.model_pool import ModelPoint, ModelPool, Task
from drillrig.comparison.targets import SpectralTarget, load_run, with_seed
from drillrig.datasets.fieldlike import write_fieldlike_run
from drillrig.datasets.hidden import HiddenDataset, draw_nuisance, write_hidden_dataset
from drillrig.diagnosis.runs import diagnose, make_settings
from drillrig.diagnosis.selection import default_candidates, parameter_grid
from drillrig.simulation import Conditions, Parameters, simulate
from drillrig.utils.errors import DrillrigError

STEADY_S = 16.0
# the null data by the model's own sensors (null_route="model"): the measurement's route is tested in
# tests/comparison/test_targets.py and costs about 0.3 s a run, which these tests' many diagnoses would pay
FAST = dict(seeds=(0,), max_duration_s=12.0, grid_points=3, bootstrap=20, workers=2, progress=False, null_route="model",
            calibrate_params=("masses.row_unit_kg", "tires.packer.stiffness_n_per_m"), estimate_inputs=0)
# the two effects on a baseline off in the parameters the test calibrates (the others: see OUTSIDE)
TWO = HiddenDataset("two_effects", "residue_clumps", {"clumps_per_m": 0.6}, first_seed=9600,
                    nuisance={"masses.row_unit_kg": 0.08, "tires.packer.stiffness_n_per_m": -0.1},
                    more_effects=(("furrow_soil_strength", {"packer_amplitude": 0.25}),))
CLUMPS = HiddenDataset("clumps", "residue_clumps", {"clumps_per_m": 0.8}, first_seed=9650,
                       nuisance={"masses.row_unit_kg": -0.1})
# near the top of its range (0 .. 5 /m); stone_impacts stands in for part of it at its own range's bound
STRONG_CLUMPS = HiddenDataset("strong_clumps", "residue_clumps", {"clumps_per_m": 4.6}, first_seed=9770,
                              nuisance={"masses.row_unit_kg": 0.06})
OUTSIDE = HiddenDataset("outside", "power_plugins:FieldUndulation", {"wavelength_m": 1.5, "amplitude_m": 0.004},
                        first_seed=9700, nuisance=draw_nuisance(np.random.default_rng(9700), 0.1))


@pytest.fixture(scope="session")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("diagnose_data")
    cache = {}

    def get(spec):
        if spec.name not in cache:
            cache[spec.name] = write_hidden_dataset(root, spec, steady_s=STEADY_S)
        return cache[spec.name]

    return get


@pytest.fixture(scope="session")
def two_effects(made):
    return diagnose(made(TWO), ["residue_clumps", "furrow_soil_strength", "stone_impacts"], max_effects=2, **FAST)


# ------------------------------------------------------------------------------------------
# grids and settings
# ------------------------------------------------------------------------------------------
def test_every_grid_holds_effect_off_and_reaches_the_ends_of_the_range():
    v, off = parameter_grid(0.0, 5.0, 4)
    assert off == 0 and v[0] == 0.0 and v[-1] == 5.0 and np.allclose(v[2:] / v[1:-1], 3.0)
    v, off = parameter_grid(-0.9, 0.9, 4)
    assert v[off] == 0.0 and v[0] == -0.9 and v[-1] == 0.9 and list(v) == sorted(v)
    v, off = parameter_grid(1e3, 1e6, 4)        # a range that does not reach 0: off at its low end
    assert off == 0 and v[0] == 1e3 and v[-1] == 1e6 and v.size == 5


def test_settings_keep_the_old_names_as_deprecated_aliases_and_refuse_unknown_ones():
    with pytest.warns(DeprecationWarning, match="is deprecated"):
        s = make_settings(n_jobs=3, band_hz=(1.0, 10.0))
    assert s.workers == 3 and s.band_of_interest_hz == (1.0, 10.0)
    with pytest.raises(DrillrigError, match="bootstrap"):
        make_settings(bootstrapp=10)


def test_a_raw_run_is_processed_in_memory_and_its_file_left_as_it_was(tmp_path):
    res = simulate(Conditions(1.1, 5500.0, 25.0, duration_s=12.0, seed=9500))
    path = write_fieldlike_run(tmp_path / "run.h5", res, run_id="raw", seed=1)
    before = path.read_bytes()
    run = load_run(path)
    assert path.read_bytes() == before
    with h5py.File(path) as h:
        assert "processed" not in h
    assert run.speed_mps == 1.1 and 10.0 < run.duration_s <= 12.0 and "ru_accel_z" in run.spectrum.psd


# ------------------------------------------------------------------------------------------
# the likelihood on the real simulator and the real processing chain
# ------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_on_field_like_runs_of_the_model_the_deviance_is_about_one_per_bin(made):
    """The null the statistic rests on, checked on the simulator: field-like raw runs (the processing
    chain of a measurement) of the model against its own ensemble (other seeds, processed() route)
    give a deviance of ~1 per bin and ~5 % of bins beyond ±1.96; a boom 40 % heavier on walking-axle
    tires 30 % softer does not."""
    spec = HiddenDataset("null_check", None, {}, first_seed=9900)
    target = SpectralTarget(made(spec), max_duration_s=STEADY_S)
    with ModelPool(workers=2, progress=False) as pool:
        def residuals(point):
            tasks = [Task(with_seed(c, s), point, target.summarise) for c in target.conditions() for s in (0, 1, 2)]
            out = pool.map(tasks)
            return target.residuals([out[3 * i:3 * i + 3] for i in range(len(target.runs))]).normalised

        d = residuals(ModelPoint())
        off = residuals(ModelPoint.make({"masses.boom_kg": 2450.0 * 1.4,
                                         "tires.walking_axle.stiffness_n_per_m": 407300.0 * 0.7}))
    assert np.mean(d**2) == pytest.approx(1.0, abs=0.25)
    assert 0.02 < np.mean(np.abs(d) > 1.96) < 0.09
    assert np.mean(off**2) > 1.5 * np.mean(d**2)


# ------------------------------------------------------------------------------------------
# two planted effects on a nuisance baseline
# ------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_forward_selection_finds_two_planted_effects(two_effects):
    d = two_effects
    assert {c.effect for c in d.selected} == {"residue_clumps", "furrow_soil_strength"}, d.table()
    first = d.rounds[0]
    assert first.ranking[0].effect in ("residue_clumps", "furrow_soil_strength") and first.ranking[0].significant
    assert d.rounds[1].model_effects[-1][0] == first.best.effect          # recalibrated with the winner on
    # the first effect tested again with the second in, and still needed
    (back,) = [r for r in d.rounds if r.kind == "backward"]
    assert back.tested == first.best.effect and back.keeps, d.table()
    assert [e[0] for e in back.model_effects] == [d.rounds[1].best.effect]
    assert "stone_impacts" not in {c.effect for c in d.selected}
    for r in d.rounds:
        assert np.isfinite(r.threshold) and r.n_null >= 19
    # the runs' power: the planted strength lies above the one found half the time
    clumps = next(c for c in first.ranking if c.effect == "residue_clumps")
    assert len(clumps.power["rates"]) == len(clumps.power["values"]) and clumps.power["replicates"] == 20
    assert clumps.detectable and clumps.power["half"][0] < 0.6, clumps.power


@pytest.mark.slow
def test_the_fitted_strengths_land_near_the_planted_ones(two_effects):
    fits = {e["effect"]: e for e in two_effects.selected_effects}     # as in the final, jointly fitted model
    assert 0.5 < fits["residue_clumps"]["params"]["clumps_per_m"] / 0.6 < 2.0, two_effects.table()
    assert 0.1 < abs(fits["furrow_soil_strength"]["params"]["packer_amplitude"]) < 0.6, two_effects.table()
    assert fits["residue_clumps"]["uncertainty"] > 0
    for c in two_effects.selected:         # each round's interval of its winner's strength, at the level it says
        iv = fits[c.effect]["interval"]
        assert iv["replicates"] == 20 and iv["level"] >= 0.9 and iv["low"] < iv["high"], iv
    assert fits["residue_clumps"]["interval"]["low"] > 0.0          # significant: off is outside
    assert "% interval" in " ".join(two_effects.sentences())
    winner = two_effects.rounds[0].best
    assert winner.verified is not None and "error_db" in winner.verified
    assert winner.verified["error_db"] < winner.error_before_db                # the model, not the emulator
    assert sum(a < b for a, b in zip(winner.after_per_run_db, winner.before_per_run_db)) >= 3   # held out


@pytest.mark.slow
def test_a_strong_effect_near_the_top_of_its_range_is_taken_and_a_stand_in_at_its_bound_is_refined_first(made):
    d = diagnose(made(STRONG_CLUMPS), ["residue_clumps", "stone_impacts"], **{**FAST, "max_effects": 1})
    first = d.rounds[0]
    clumps, stones = (next(c for c in first.ranking if c.effect == e) for e in ("residue_clumps", "stone_impacts"))
    assert first.taken == "residue_clumps" and not clumps.suspect, d.table()
    assert 3.0 < clumps.params["clumps_per_m"] <= 5.0
    # the stones' fit reached its range's bound: the last segment of its grid was halved and the fit made again
    grid, _ = parameter_grid(0.0, 2.0, FAST["grid_points"])
    middle = 0.5 * (grid[-2] + grid[-1])
    assert stones.params["stones_per_m"] == pytest.approx(2.0), d.table()
    assert [(a["value"], a["why"]) for a in stones.grid_added] == [(pytest.approx(middle), "refined")]
    assert stones.grid == pytest.approx(sorted([*grid, middle]))
    assert stones.suspect and f"also with its last segment refined at stones_per_m = {middle:.3g} 1/m" in \
        stones.suspect_reason


# ------------------------------------------------------------------------------------------
# an input outside the library
# ------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_an_input_outside_the_library_is_not_claimed_and_is_reported_unexplained(made):
    d = diagnose(made(OUTSIDE), ["residue_clumps", "furrow_smoothing", "stone_impacts"],
                 **{**FAST, "max_effects": 1})
    assert not d.selected, d.table()
    lines = [u for u in d.unexplained if u["kind"] == "speed_proportional"]
    assert lines, d.table()
    assert any(abs(u["wavelength_m"] / 1.5 - 1.0) < 0.05 for u in lines), d.table()
    # "none significant" comes with what these runs could have found
    assert all(c.power is not None for c in d.ranking)
    assert any("half of the time" in x or "cannot show" in x for x in d.sentences()), d.sentences()


# ------------------------------------------------------------------------------------------
# the command: text, JSON, HTML, failed runs
# ------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_command_prints_the_ranking_and_failures_and_writes_json_and_a_report(made, tmp_path, capsys):
    runs = [str(p) for p in made(CLUMPS)]
    out_json, report, final = tmp_path / "d.json", tmp_path / "report", tmp_path / "final.yaml"
    assert main(["diagnose", *runs, "--effects", "residue_clumps,diagnose_plugins:PackerLift",
                 "--params", "masses.row_unit_kg", "--seeds", "1", "--grid", "3", "--bootstrap", "19",
                 "--max-duration", "12", "--max-effects", "1", "--workers", "2", "--no-progress",
                 "--json", str(out_json), "--report", str(report), "--out", str(final)]) == 0
    text = capsys.readouterr().out
    assert "residue_clumps" in text and "before → after" in text and "diagnosis:" in text
    assert "failed model runs:" in text and "PackerLift at lift_n = 6.67e+03 N" in text and "left its range" in text
    d = json.loads(out_json.read_text())
    assert [r["effect"] for r in d["ranking"]][0] == "residue_clumps" and d["ranking"][0]["significant"]
    for row in d["ranking"]:
        assert {"effect", "params", "error_before_db", "error_after_db", "significant", "suspect",
                "p_value", "gain", "failures"} <= set(row)
    lift = next(r for r in d["ranking"] if r["effect"].endswith("PackerLift"))
    assert [f["value"] for f in lift["failures"]] == pytest.approx([20000 / 3, 20000])
    assert {"params", "uncertainty", "warnings"} <= set(d["calibration"])
    assert set(d["calibration"]["params"]) == {"masses.row_unit_kg"}
    g = d["ground_speed_factor"]
    assert g is None or {"value", "uncertainty"} <= set(g)
    assert isinstance(d["unexplained"], list)
    for u in d["unexplained"]:
        assert {"kind", "wavelength_m", "frequency_hz", "signals", "excess_db", "input_estimate"} <= set(u)
    page = (report / "index.html").read_text()
    assert "left its range" in page and "lift_n = 6.67e+03 N" in page
    assert (report / "diagnose_ru_accel_z.png").stat().st_size > 1000
    assert "drillrig compare" in text and "--effect residue_clumps:clumps_per_m=" in text
    # the final model (baseline refitted with the winner) as a parameter set the next command uses
    assert f"--parameter-set {final}" in text
    fitted = Parameters.load(final)["masses.row_unit_kg"]
    assert fitted == pytest.approx(d["final_calibration"]["params"]["masses.row_unit_kg"], rel=1e-5)
    assert fitted != pytest.approx(Parameters.load(None)["masses.row_unit_kg"])


def test_the_command_names_a_bad_option_without_a_traceback(capsys):
    with pytest.raises(SystemExit) as e:
        main(["diagnose", "x.h5", "--bootstrap", "5"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--bootstrap" in err and "[19, inf]" in err and "Traceback" not in err
    assert main(["diagnose", "x.h5", "--effects", "residue_clumpz"]) == 2      # before any run is read
    err = capsys.readouterr().err
    assert "residue_clumpz" in err and "residue_clumps" in err


def test_user_plugins_are_candidates_by_import_path_only():
    assert "diagnose_plugins:PackerLift" not in default_candidates()
    assert "residue_clumps" in default_candidates() and "furrow_input" not in default_candidates()


def test_a_refit_pushes_a_parameter_to_its_bound_only_by_more_than_the_calibration_allows():
    from drillrig.diagnosis.selection import pushed_to_bound

    keys = ["near_bound_small_shift", "pushed_up", "already_at_bound", "pushed_down", "big_shift_inside"]
    z = [1.95, 0.5, 1.99, -0.2, 0.0]
    delta = [0.05, 1.5, 0.5, -1.9, 1.5]
    sd = [0.3, 0.3, 0.3, 0.3, 0.3]
    assert pushed_to_bound(z, delta, sd, keys) == ["pushed_up", "pushed_down"]


def _pushed(name, gain, pushed, extra_reason=""):
    from drillrig.diagnosis.selection import pushed_reason

    c = _candidate(name, gain, suspect=True)
    c.pushed, c.at_bound = pushed, extra_reason
    c.suspect_reason = "; ".join(filter(None, [extra_reason, pushed_reason(pushed)]))
    return c


def _joint_calibration(**z):
    """What take_winner reads of the joint calibration: its parameters' standardised values."""
    from types import SimpleNamespace

    return None, SimpleNamespace(keys=list(z), z=list(z.values()))


def test_a_leader_suspect_only_for_its_linear_push_is_taken_when_the_joint_calibration_keeps_the_parameter_inside():
    from drillrig.diagnosis.selection import Round, take_winner

    def round_of(*ranking):
        return Round([], None, list(ranking), 100.0, [], 19, 0.05)

    asked = []

    def inside(c):
        asked.append(c.effect)
        return _joint_calibration(**{"soil.kphi": 1.4, "masses.boom": 2.0})

    lead = _pushed("friction", 976.0, ["soil.kphi"])
    best, recal = take_winner(round_of(lead, _pushed("clumps", 128.0, ["soil.kphi"])), inside)
    assert best is lead and asked == ["friction"] and recal[1].z == [1.4, 2.0]
    assert not lead.suspect and lead.push_check == {"calibrated_z": {"soil.kphi": 1.4}, "inside": True}
    assert "keeps it inside (soil.kphi at z = +1.40" in _push_check_text(lead)
    # the model agrees with the refit: the parameter ends at its bound, the candidate stays suspect
    stays = _pushed("friction", 976.0, ["soil.kphi"])
    assert take_winner(round_of(stays), lambda c: _joint_calibration(**{"soil.kphi": -2.0})) == (None, None)
    assert stays.suspect and stays.push_check["inside"] is False and "stays suspect" in _push_check_text(stays)


def test_only_significant_candidates_suspect_for_nothing_but_a_push_are_checked_best_first():
    from drillrig.diagnosis.selection import Round, take_winner

    def never(c):
        raise AssertionError(f"{c.effect} should not be recalibrated")

    at_bound_too = _pushed("at_range_bound_too", 900.0, ["soil.kphi"], "x fitted at the bound of its range")
    pushed_low = _pushed("pushed_low", 150.0, ["soil.kphi"])
    pushed_low.significant = False
    for ranking in ([at_bound_too], [pushed_low]):
        assert take_winner(Round([], None, ranking, 100.0, [], 19, 0.05), never) == (None, None)
    # below a first-ranked candidate that is not significant, a pushed one is checked and taken when cleared
    asked = []

    def calibrated(**z):
        def recalibrate(c):
            asked.append(c.effect)
            return _joint_calibration(**z[c.effect])
        return recalibrate

    second = _pushed("second", 300.0, ["soil.kphi"])
    first = _candidate("first_not_significant", 500.0, significant=False)
    best, _ = take_winner(Round([], None, [first, second], 100.0, [], 19, 0.05),
                          calibrated(second={"soil.kphi": 1.2}))
    assert best is second and asked == ["second"] and not second.suspect
    # a pushed leader the model does not clear gives way to the next, pushed or clean, in rank order;
    # the clean one carries no check and nothing below the one taken is recalibrated
    asked.clear()
    leader, runner_up, clean = _pushed("pushed", 900.0, ["k"]), _pushed("pushed_too", 600.0, ["k"]), \
        _candidate("clean", 400.0)
    best, _ = take_winner(Round([], None, [leader, runner_up, clean], 100.0, [], 19, 0.05),
                          calibrated(pushed={"k": 3.0}, pushed_too={"k": -2.5}, clean={"k": 0.0}))
    assert best is clean and asked == ["pushed", "pushed_too", "clean"] and clean.push_check is None
    assert leader.suspect and runner_up.suspect and runner_up.push_check == {"calibrated_z": {"k": -2.5},
                                                                              "inside": False}
    asked.clear()
    runner_up = _pushed("pushed_too", 600.0, ["k"])
    best, _ = take_winner(Round([], None, [_pushed("pushed", 900.0, ["k"]), runner_up, _candidate("clean", 400.0)],
                                100.0, [], 19, 0.05), calibrated(pushed={"k": 3.0}, pushed_too={"k": 1.5}))
    assert best is runner_up and asked == ["pushed", "pushed_too"]


def _push_check_text(c):
    from drillrig.diagnosis.runs import _push_check_sentence

    return _push_check_sentence(c)


def test_a_candidate_takes_a_parameter_back_from_its_bound_only_by_more_than_the_calibration_allows():
    from drillrig.diagnosis.selection import relieved_from_bound

    keys = ["taken_back", "nudged", "inside_already", "moved_further_out", "taken_back_down", "swung_across"]
    z = [1.99, 2.0, 1.2, -2.0, -1.99, 2.0]
    delta = [-1.3, -0.1, -1.0, -0.5, 0.9, -4.0]
    sd = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
    assert relieved_from_bound(z, delta, sd, keys) == ["taken_back", "taken_back_down"]


def test_a_parameter_at_its_bound_names_the_effects_it_may_stand_in_for():
    from drillrig.diagnosis.runs import _relief_sentences
    from drillrig.diagnosis.selection import Round

    damping, friction, other = (_candidate(n, g, False) for n, g in (("side_damping", 19.0), ("friction", 65.0),
                                                                       ("unrelated", 3.0)))
    damping.relieves = friction.relieves = ["row_unit.link_damping"]
    ranking = [friction, damping, other]
    (text,) = _relief_sentences(Round([], None, ranking, 30.0, [], 25, 0.05), [])
    assert text.startswith("The calibration put row_unit.link_damping at the bound")
    assert text.index("friction (") < text.index("side_damping (") and "unrelated" not in text
    assert "statistic 19.0, p = 0.05" in text and "take it back inside" in text
    # a selected effect that takes it back inside explains it: the others are not offered as leads
    (text,) = _relief_sentences(Round([], None, ranking, 30.0, [], 25, 0.05), [friction])
    assert "with friction in the model it comes back inside (side_damping (" in text
    assert "would take it back too" in text and "standing in for" not in text
    assert _relief_sentences(Round([], None, [other], 30.0, [], 25, 0.05), []) == []


def _candidate(name, gain, significant=True, suspect=False, power=None):
    from drillrig.diagnosis.selection import CandidateResult

    return CandidateResult(effect=name, params={"x": 0.5}, main_parameter="x", units="mm", bounds=(0.0, 1.0), grid=[],
                           error_before_db=2.0, error_after_db=1.9, before_per_run_db=[], after_per_run_db=[],
                           held_out_params=[], gain=gain, in_sample_gain=gain, p_value=0.05,
                           significant=significant, suspect=suspect, suspect_reason="", baseline_shift={}, power=power)


def test_none_significant_says_what_the_runs_could_have_found_and_what_they_cannot_show():
    from drillrig.diagnosis.runs import _power_sentences
    from drillrig.diagnosis.selection import Round

    def power(rates, half):
        return {"values": [0.0, 0.3, 1.0], "rates": rates, "replicates": 25, "half": half, "nine_tenths": []}

    ranking = [_candidate("strong_one", 10.0, False, power=power([0.04, 0.6, 1.0], [0.25])),
               _candidate("absorbed", 5.0, False, power=power([0.04, 0.1, 0.3], []))]
    text = " ".join(_power_sentences(Round([], None, ranking, 30.0, [], 25, 0.05), []))
    assert "strong_one from x = 0.25 mm" in text and "25 null data sets" in text
    assert "cannot show absorbed at any strength" in text and "strong_one" not in text.split("cannot show")[1]
    assert ranking[1].detectable is False and ranking[0].detectable is True
    assert _candidate("unmeasured", 1.0).detectable is None
    # the effect selected is not repeated
    assert "strong_one" not in " ".join(_power_sentences(Round([], None, ranking, 30.0, [], 25, 0.05), [ranking[0]]))


def test_candidates_within_the_threshold_of_the_winner_are_named_as_not_told_apart():
    from drillrig.diagnosis.selection import Round

    cand = _candidate

    ranking = [cand("furrow", 167.0), cand("suspect_one", 160.0, suspect=True), cand("tillage", 159.0),
               cand("far_below", 60.0), cand("not_significant", 150.0, significant=False)]
    r = Round([], None, ranking, threshold=66.0, null_max=[], n_null=19, alpha=0.05)
    assert r.best.effect == "furrow"
    assert r.not_told_apart == ["tillage"]          # 8 short of the winner, under the threshold of 66
    assert Round([], None, ranking, threshold=5.0, null_max=[], n_null=19, alpha=0.05).not_told_apart == []
    assert Round([], None, [cand("a", 10.0, significant=False)], 5.0, [], 19, 0.05).not_told_apart == []


def test_settings_take_one_name_and_a_seed_count_as_the_command_line_does():
    s = make_settings(seeds=3, calibrate_params="masses.boom_kg", signals="ru_accel_z")
    assert s.seeds == (0, 1, 2) and s.calibrate_params == ("masses.boom_kg",) and s.signals == ("ru_accel_z",)
    with pytest.raises(DrillrigError, match="diagnose: seeds: expected a count of seeds"):
        make_settings(seeds=[-1])


def test_one_run_or_one_speed_is_said_and_a_peak_there_is_not_called_moving_with_speed():
    from drillrig.diagnosis.runs import Diagnosis
    from drillrig.diagnosis.selection import Round

    peak = {"signal": "ru_accel_z", "kind": "speed_proportional", "wavelength_m": 0.66, "matches": None,
            "runs": [{"run_id": "a", "speed_mps": 2.2, "f_hz": 3.33}, {"run_id": "b", "speed_mps": 2.2, "f_hz": 3.34}]}

    def diagnosis(speeds):
        runs = [{"run_id": f"r{i}", "speed_mps": v} for i, v in enumerate(speeds)]
        return Diagnosis(runs, make_settings(), [Round([], None, [_candidate("x", 1.0, False)], 30.0, [], 19, 0.05)],
                         [peak], [], {})

    text = " ".join(diagnosis([2.2, 2.2]).sentences())
    assert "Every run is at 2.2 m/s" in text and "peak (fixed or moving with speed)" in text
    assert "One run" not in text
    assert "One run: the gain is in-sample" in " ".join(diagnosis([2.2]).sentences())
    several = " ".join(diagnosis([1.1, 2.2]).sentences())
    assert "peak moving with speed" in several and "Every run is at" not in several


def test_the_ground_speed_factor_is_used_only_when_the_model_at_it_fits_the_runs_better():
    from types import SimpleNamespace

    from drillrig.comparison.model_pool import Failure
    from drillrig.diagnosis.runs import check_ground_speed

    better = check_ground_speed(SimpleNamespace(chi2=1842.0), SimpleNamespace(chi2=1500.0))
    assert better["used"] and better["chi2_ground_speed"] == 1500.0 and "rejected" not in better
    worse = check_ground_speed(SimpleNamespace(chi2=1098.0), SimpleNamespace(chi2=1842.0))
    assert not worse["used"] and "fits the runs worse (χ² 1842 against 1098" in worse["rejected"]
    failed = check_ground_speed(SimpleNamespace(chi2=1098.0), Failure("run_2p2", "unstable"))
    assert not failed["used"] and "failed" in failed["rejected"]


def test_the_next_command_carries_the_set_the_factor_and_the_effects_quoted_for_the_shell():
    import shlex
    from types import SimpleNamespace

    from drillrig.diagnosis.cli import next_compare_command
    from drillrig.diagnosis.runs import Diagnosis

    g = {"value": 0.95, "uncertainty": 0.01, "used": True, "factors": [0.9213, 1.0],
         "per_run": [{"run_id": "a", "value": 0.9213, "uncertainty": 0.01, "n_lines": 2, "used": True},
                     {"run_id": "b", "value": 1.004, "uncertainty": 0.02, "n_lines": 1, "used": False}]}
    found = Diagnosis([{"run_id": "a", "path": "acq 1.1.h5"}, {"run_id": "b", "path": "run.h5"}], make_settings(),
                      [], [], [], {}, ground_speed_factor=g)
    d = SimpleNamespace(speed_factor_of=found.speed_factor_of,
                        selected_effects=[{"effect": "residue_clumps", "main_parameter": "clumps_per_m",
                                           "params": {"clumps_per_m": 0.61234}}])
    line = next_compare_command(d, "acq 1.1.h5", "final set.yaml")
    assert shlex.split(line) == ["drillrig", "compare", "acq 1.1.h5", "--sim", "--parameter-set", "final set.yaml",
                                 "--speed-factor", "0.9213", "--effect", "residue_clumps:clumps_per_m=0.6123"]
    assert "--speed-factor" not in next_compare_command(d, "run.h5")          # its own factor was not used
    g["used"] = False
    assert "--speed-factor" not in next_compare_command(d, "acq 1.1.h5")


def test_the_winner_sentence_gives_the_model_s_own_per_run_errors_beside_the_linear_prediction():
    from drillrig.diagnosis.runs import Diagnosis
    from drillrig.diagnosis.selection import Round

    winner = _candidate("clumps", 300.0)
    winner.before_per_run_db, winner.after_per_run_db = [3.4, 4.6], [3.0, 3.5]       # the linear refit: both lower
    winner.verified = {"error_db": 3.5, "error_per_run_db": [3.49, 3.52]}               # the model: one lower
    runs = [{"run_id": "a", "speed_mps": 1.1}, {"run_id": "b", "speed_mps": 2.2}]
    text = " ".join(Diagnosis(runs, make_settings(), [Round([], None, [winner], 100.0, [], 19, 0.05, taken="clumps")],
                              [], [],
                              {}).sentences())
    assert "(held out), lower on 2 of 2 runs; simulated at the fit" in text and "3.50 dB, lower on 1 of 2" in text


def test_the_diagnosis_says_what_the_recalibrated_model_confirmed_and_what_it_did_not():
    from drillrig.diagnosis.runs import Diagnosis
    from drillrig.diagnosis.selection import Round

    mirage, winner = _candidate("stones", 400.0), _candidate("clumps", 300.0)
    mirage.confirmed, mirage.gain_simulated, mirage.dispersion = False, 40.0, 2.0
    winner.confirmed, winner.gain_simulated, winner.dispersion = True, 500.0, 2.0
    runs = [{"run_id": "a", "speed_mps": 1.1}, {"run_id": "b", "speed_mps": 2.2}]
    d = Diagnosis(runs, make_settings(), [Round([], None, [mirage, winner], 100.0, [], 19, 0.05, taken="clumps")],
                  [], [], {})
    text = " ".join(d.sentences())
    assert "The model most likely lacks clumps" in text and "fall by 500.0 (250.0 after φ)" in text
    assert "stones was significant on the emulated fit (gain 400.0), but the model recalibrated with it gains only " \
           "20.0 after φ against the threshold 100.0" in text
    assert [c.effect for c in d.selected] == ["clumps"] and d.best is winner

def test_the_strength_resimulated_at_the_fit_widens_the_uncertainty_and_names_a_bias_of_the_fit():
    from drillrig.diagnosis.runs import _strength_sentence

    c = _candidate("clumps", 300.0)
    c.strength_spread = {"values": [], "sd": 0.12, "median": 1.25, "replicates": 19, "simulated_at": 1.03}
    text = _strength_sentence(c)
    assert "Re-simulated 19 times at the final model (x = 1.03" in text and "± 0.12 (sd)" in text
    assert "about +21 % off" in text and "(0.849 ± 0.085)" in text      # 1.03 ÷ (1.25 / 1.03)
    c.strength_spread["median"] = 1.05                  # within 10 %: no bias to speak of
    assert "off" not in _strength_sentence(c)
    c.strength_spread.update(median=1.25, sd=0.5)       # 21 % off, but the median's own error is 0.14
    assert "off" not in _strength_sentence(c)


def test_the_bias_corrected_strength_covers_the_truth_as_often_as_its_uncertainty_says():
    """Monte Carlo under the correction's own model: the fit reads the strength b times too high with
    a relative scatter (as the runs' clump count does), on the runs and on each re-simulation at the fit."""
    from drillrig.diagnosis.runs import bias_corrected

    rng = np.random.default_rng(5)
    truth, b, rel_sd, n = 0.7, 1.45, 0.08, 19
    z = []
    for _ in range(2000):
        fitted = b * truth * (1 + rel_sd * rng.standard_normal())
        refits = b * fitted * (1 + rel_sd * rng.standard_normal(n))
        bc = bias_corrected({"values": refits.tolist(), "sd": float(np.std(refits, ddof=1)),
                             "median": float(np.median(refits)), "replicates": n, "simulated_at": fitted})
        z.append((bc["value"] - truth) / bc["uncertainty"])
    z = np.abs(np.array(z))
    assert 0.62 < np.mean(z < 1) < 0.76 and 0.92 < np.mean(z < 2) < 0.98      # nominal 68 % and 95 %
    uncorrected = b * truth * (1 + rel_sd * rng.standard_normal(2000))
    assert np.mean(np.abs(uncorrected - truth) < 2 * rel_sd * b * truth) < 0.05     # the fit itself: never


def test_a_winner_whose_fit_the_resimulation_finds_biased_is_stated_at_the_corrected_strength():
    from types import SimpleNamespace

    from drillrig.diagnosis.runs import Diagnosis
    from drillrig.diagnosis.selection import Round

    winner = _candidate("residue_clumps", 300.0)
    winner.main_parameter, winner.units, winner.params = "clumps_per_m", "1/m", {"clumps_per_m": 1.03}
    winner.strength_spread = {"values": [], "sd": 0.12, "median": 1.25, "replicates": 19, "simulated_at": 1.03}
    final = SimpleNamespace(effects=[("residue_clumps", {"clumps_per_m": 1.03})],
                            uncertainty={"effect:residue_clumps.clumps_per_m": 0.02})
    d = Diagnosis([{"run_id": "a", "speed_mps": 1.1}], make_settings(),
                  [Round([], None, [winner], 100.0, [], 19, 0.05, taken=winner.effect)], [], [], {}, final=final)
    (e,) = d.selected_effects
    assert e["params"]["clumps_per_m"] == 1.03 and e["uncertainty"] == 0.12     # the model keeps its fit
    assert e["bias_corrected"]["value"] == pytest.approx(1.03 ** 2 / 1.25)
    text = " ".join(d.sentences())
    assert "residue_clumps (clumps_per_m ≈ 0.849 ± 0.085 1/m, the fit with the baseline (1.03) corrected" in text
    winner.strength_spread["median"] = 1.05                                     # no bias: the fit as it is
    assert "clumps_per_m = 1.03 1/m ± 0.12, fitted with the baseline" in " ".join(d.sentences())


def test_an_effect_a_later_one_makes_unneeded_is_dropped_and_one_still_needed_is_kept():
    """Forward selection takes the first of candidates the runs do not tell apart; the backward round
    tests it again, alone, on the model with the later effect in: not significant there, it is dropped."""
    from drillrig.diagnosis.runs import Diagnosis, make_settings
    from drillrig.diagnosis.selection import Round

    def rounds(still_needed):
        stand_in, real = _candidate("furrow_smoothing", 140.0), _candidate("residue_clumps", 188.0)
        again = _candidate("furrow_smoothing", 180.0 if still_needed else 12.0, significant=still_needed)
        return [Round([], None, [stand_in, _candidate("residue_clumps", 138.0)], 107.0, [], 19, 0.05,
                      taken="furrow_smoothing"),
                Round([("furrow_smoothing", {})], None, [real], 86.0, [], 19, 0.05, taken="residue_clumps"),
                Round([("residue_clumps", {})], None, [again, _candidate("stone_impacts", 3.0, significant=False)],
                      95.0, [], 19, 0.05, kind="backward", tested="furrow_smoothing")]

    def diagnosis(rs):
        return Diagnosis(runs=[{"speed_mps": v} for v in (1.1, 2.2)], settings=make_settings(), rounds=rs, peaks=[],
                         broadband=[], timing={})

    dropped = diagnosis(rounds(still_needed=False))
    assert [c.effect for c in dropped.selected] == ["residue_clumps"] and dropped.dropped == ["furrow_smoothing"]
    said = " ".join(dropped.sentences())
    assert "With residue_clumps in the model, furrow_smoothing is no longer needed: its held-out gain there, 12.0, " \
           "is short of the threshold 95.0" in said
    assert "The model most likely lacks residue_clumps" in said and "lacks furrow_smoothing" not in said
    kept = diagnosis(rounds(still_needed=True))
    assert [c.effect for c in kept.selected] == ["furrow_smoothing", "residue_clumps"] and kept.dropped == []
    assert "furrow_smoothing is still needed with residue_clumps in the model" in " ".join(kept.sentences())
