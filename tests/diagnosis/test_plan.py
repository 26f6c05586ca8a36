"""diagnose --plan (diagnosis.plan): the next run that tells the leading candidates apart.

First on a synthetic world whose spectra are known analytically (arrays, no simulation): four
measured "runs" at one depth, on which a speed-only broadband effect and one that grows with depth
make the same spectra, and a planned run at the same or at another depth.  The plan's power is
checked against an independent count: the share of fresh data sets, drawn from the true spectra
(not from null data plus a signature), on which the true candidate wins.  Then on the simulator
(slow): model-made field-like runs on a nuisance baseline where the diagnosis does not tell two
candidates apart; the run the plan proposes, simulated with the hidden truth and added, makes the
true one win.
"""
import numpy as np
import pytest

from drillrig.comparison import effect_test, likelihood
from drillrig.datasets.hidden import HiddenDataset, write_hidden_dataset, write_hidden_run
from drillrig.diagnosis.plan import PlannedUnit, Question, question_power
from drillrig.diagnosis.runs import diagnose

F = np.arange(1.0, 12.0, 0.5)
SPEEDS = np.array([1.1, 2.2, 3.3, 4.4])
NU, MU = 20.0, 30.0
VALUES = np.array([0.0, 0.1, 0.3, 0.9])


def spectrum(speeds, depths_mm, effect=None, value=0.0):
    """(units, signals, bins): a resonance rising with speed, and ``speed_only`` broadband power in
    proportion to speed, or ``with_depth`` the same times depth / 25 mm (the two alike at 25 mm), or
    ``deep_only`` times depth / 25 mm − 1 (nothing at 25 mm)."""
    speeds, depths = np.asarray(speeds, float), np.asarray(depths_mm, float)
    r = F[None, :] / 4.0
    a = speeds[:, None] / ((1 - r**2) ** 2 + (0.4 * r) ** 2) + 0.05
    s = np.stack([a, 0.5 * a * (1 + F / 5.0)], axis=1)
    scale = (0.0 if effect is None else value) * (speeds / 4.4)[:, None, None]
    if effect == "with_depth":
        scale = scale * (depths / 25.0)[:, None, None]
    elif effect == "deep_only":
        scale = scale * (depths / 25.0 - 1.0)[:, None, None]
    return s + scale * s.mean(axis=2, keepdims=True)


def world(speeds, depths, rng, n_null):
    """A unit set's model (no baseline parameter: the baseline is right), its grids and null data."""
    x0 = np.log(spectrum(speeds, depths))
    base = effect_test.Baseline(np.zeros(0), np.zeros(x0.shape + (0,)),
                                likelihood.FisherZ(np.full(len(speeds), NU), np.full(len(speeds), np.inf)))
    grids = {name: effect_test.Grid(name, VALUES, np.log([spectrum(speeds, depths, name, v) for v in VALUES]), 0)
             for name in ("speed_only", "with_depth", "deep_only")}
    reps = np.log(spectrum(speeds, depths)[None] * rng.chisquare(NU, (n_null, len(speeds), 2, F.size)) / NU)
    return base, x0, grids, reps


def measured(rng, truth, value, n_null=60):
    """Four runs at 25 mm made with ``truth``, and the diagnosis' detail of them."""
    base, x0, grids, reps = world(SPEEDS, [25.0] * 4, rng, n_null)
    y = np.log(spectrum(SPEEDS, [25.0] * 4, truth, value) * rng.chisquare(NU, (4, 2, F.size)) / NU)
    fits = {n: effect_test.fit_candidate(y[None], base, g) for n, g in grids.items()}
    return y, {"base": base, "x0": x0, "grids": grids, "replicates": reps, "fits": fits}


def planned(depth_mm, rng, detail, n_null=60):
    """A planned run at 4.4 m/s and ``depth_mm``, each candidate's model at its fit to the measured runs too."""
    base, x0, grids, reps = world([4.4], [depth_mm], rng, n_null)
    at_fit = {n: np.log(spectrum([4.4], [depth_mm], n, float(f.value[0]))) for n, f in detail["fits"].items()}
    return PlannedUnit(base, x0, grids, reps, at_fit)


QUESTION = Question("tell_apart", ("speed_only", "with_depth"), 0)


def test_at_the_measured_depth_a_planned_run_cannot_tell_them_apart_and_at_another_it_can():
    rng = np.random.default_rng(28)
    y, detail = measured(rng, "with_depth", 0.3)
    same = question_power(QUESTION, detail, y, [(planned(25.0, rng, detail), 0)], alpha=0.05, n=60)
    other = question_power(QUESTION, detail, y, [(planned(50.0, rng, detail), 0)], alpha=0.05, n=60)
    assert same["power"] <= 0.1                      # identical spectra at 25 mm: nothing to tell them by
    assert other["power"] > same["power"] + 0.3
    assert set(other["rates"]) == {"speed_only", "with_depth"}


def test_a_second_run_raises_the_power_and_a_repeat_draws_other_null_data():
    """A weak effect (0.08) that one run at 50 mm tells apart about half the time: the same run twice
    (other null data sets for the repeat: it is another run) does better, by more than the Monte-Carlo
    error of 100 data sets."""
    rng = np.random.default_rng(1)
    y, detail = measured(rng, "with_depth", 0.08, n_null=100)
    unit = planned(50.0, rng, detail, n_null=100)
    one = question_power(QUESTION, detail, y, [(unit, 0)], alpha=0.05, n=100)
    two = question_power(QUESTION, detail, y, [(unit, 0), (unit, 1)], alpha=0.05, n=100)
    assert 0.2 < one["power"] < 0.8
    assert two["power"] > one["power"] + 0.15
    same_draws = question_power(QUESTION, detail, y, [(unit, 0), (unit, 0)], alpha=0.05, n=100)
    assert same_draws["power"] != two["power"]


def test_the_planned_power_predicts_how_often_the_truth_wins_on_fresh_runs():
    """The power from null data plus a hypothesis' signature against an independent count: for each
    candidate taken as the truth at the strength the measured runs fitted it, fresh planned runs drawn
    from its spectra (not null data plus a signature) beside the measured runs, analysed as a diagnosis
    would (threshold from the same joint null), tell it apart in about the predicted share."""
    rng = np.random.default_rng(3)
    y, detail = measured(rng, "with_depth", 0.08, n_null=100)
    unit = planned(50.0, rng, detail, n_null=100)
    predicted = question_power(QUESTION, detail, y, [(unit, 0)], alpha=0.05, n=100)
    base = detail["base"].joined(unit.base)
    grids = [detail["grids"][n].joined(unit.grids[n]) for n in QUESTION.candidates]
    x0 = np.concatenate([detail["x0"], unit.log_x0])
    null = np.concatenate([detail["replicates"], unit.replicates], axis=1)
    thr = effect_test.threshold(effect_test.null_gains(null, base, grids, x0), 0.05)
    n = 150
    shares = []
    for t, name in enumerate(QUESTION.candidates):
        value = float(detail["fits"][name].value[0])
        fresh = np.log(spectrum([4.4], [50.0], name, value)[None] * rng.chisquare(NU, (n, 1, 2, F.size)) / NU)
        ys = np.concatenate([np.broadcast_to(y, (n,) + y.shape), fresh], axis=1)
        counted = effect_test.separation_rates(ys, base, grids, thr, t, x0)["wins"]
        p = predicted["rates"][name]["wins"]
        se = np.sqrt(p * (1 - p) / 100 + counted * (1 - counted) / n)
        assert abs(counted - p) < 3 * se + 0.05, (name, p, counted)
        shares.append(p)
    assert min(shares) < 0.9          # a case the plan is unsure of, where the check can fail
    assert predicted["power"] == min(shares)


def test_what_the_runs_cannot_show_two_planned_runs_at_another_depth_can():
    """An effect that is nothing at the runs' 25 mm is found on them at chance level only, whatever its
    strength.  One planned run at 50 mm cannot show it either: the statistic holds out one run at a
    time, and an effect seen in one run only has nothing to be fitted on when that run is held out.
    Two at 50 mm show it at its range's end; two more at 25 mm add nothing."""
    rng = np.random.default_rng(31)
    y, detail = measured(rng, None, 0.0)
    show = Question("show", ("deep_only",), 0)
    deep, shallow = planned(50.0, rng, detail), planned(25.0, rng, detail)
    one = question_power(show, detail, y, [(deep, 0)], alpha=0.05, n=60)
    two = question_power(show, detail, y, [(deep, 0), (deep, 1)], alpha=0.05, n=60)
    same = question_power(show, detail, y, [(shallow, 0), (shallow, 1)], alpha=0.05, n=60)
    assert one["without"] <= 0.15 and one["power"] <= 0.15 and same["power"] <= 0.15
    assert two["power"] >= 0.9


# ------------------------------------------------------------------------------------------
# on the simulator: the proposed run, made by the hidden truth, decides
# ------------------------------------------------------------------------------------------
DAMPED = HiddenDataset("damped", "opener_soil_damping", {"side_viscosity_ns_per_m3": 1.0e5}, first_seed=9800,
                       nuisance={"masses.row_unit_kg": 0.08, "tires.packer.stiffness_n_per_m": -0.1})
CANDIDATES = ["opener_soil_damping", "coulomb_friction", "residue_clumps", "stone_impacts", "tillage_smoothing"]
# the null data by the model's own sensors, as in test_diagnose_runs.py (the measurement's route doubles the time)
FAST = dict(seeds=(0,), max_duration_s=12.0, grid_points=3, bootstrap=20, workers=2, progress=False,
            calibrate_params=("masses.row_unit_kg", "tires.packer.stiffness_n_per_m"), estimate_inputs=0,
            max_effects=1, null_route="model")


@pytest.mark.slow
def test_the_proposed_run_made_by_the_truth_makes_the_true_candidate_win(tmp_path):
    """Four runs at 25 mm, 5500 kPa on a baseline 8-10 % off, with the soil's resistance to the buried
    opener hidden (it grows with depth): joint friction, which damps the row unit at every depth, ranks
    first and the hidden effect second, not told apart.  The plan proposes a run; recorded from the
    hidden machine (its effect, its nuisance baseline, its instrument, a new terrain) and diagnosed with
    the others, it makes the diagnosis take the true one."""
    runs = write_hidden_dataset(tmp_path, DAMPED, steady_s=16.0)
    before = diagnose(runs, CANDIDATES, plan_runs=1, **FAST)
    r0 = before.rounds[0]
    assert r0.ranking[0].effect == "coulomb_friction" and r0.taken != "opener_soil_damping"     # the premise
    plan = before.plan
    assert plan.questions[0].candidates == ("coulomb_friction", "opener_soil_damping")
    best = plan.proposals[0]
    assert not best.screened and best.score == max(p.score for p in plan.singles if not p.screened)
    assert best.runs[0].depth_mm == 50.0            # the depth the runs lack, where the two differ
    assert "drillrig simulate" in best.commands[0] and "--depth 50" in best.commands[0]
    said = before.to_json()
    assert said["plan"]["proposals"][0]["runs"][0]["depth_mm"] == 50.0
    assert any(x.startswith("The next run:") for x in said["next_run"])
    c = best.runs[0]
    new = write_hidden_run(tmp_path / "damped" / "run_planned.h5", DAMPED, speed_mps=c.speed_mps,
                           pressure_kpa=c.pressure_kpa, depth_mm=c.depth_mm, steady_s=c.duration_s, seed=9850)
    after = diagnose([*runs, new], CANDIDATES, **FAST).rounds[0]
    assert after.taken == "opener_soil_damping"
