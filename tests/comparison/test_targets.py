"""The spectral target: which model runs stand for the measured ones."""
from dataclasses import replace

import numpy as np
import pytest

from drillrig.comparison.settings import MODEL_DURATION_CAP_S
from drillrig.comparison.targets import SpectralTarget, load_run


@pytest.fixture(scope="module")
def run(repo):
    path = repo / "sample_data" / "hidden_a" / "run_2p2mps.h5"
    if not path.exists():
        pytest.skip("sample data not made (make sample-data)")
    return load_run(path)


def test_model_runs_last_as_long_as_each_measured_window_up_to_the_cap(run):
    short = replace(run, run_id="short", window_s=(5.0, 29.0))
    long = replace(run, run_id="long", speed_mps=3.3, window_s=(5.0, 5.0 + 3 * MODEL_DURATION_CAP_S))
    conditions = {c.run_id: c for c in SpectralTarget([short, long]).conditions()}
    assert conditions["short_model"].duration_s == pytest.approx(24.0)
    assert conditions["long_model"].duration_s == pytest.approx(MODEL_DURATION_CAP_S)
    # a cap given is the one used
    (c,) = SpectralTarget([long], max_duration_s=10.0).conditions()
    assert c.duration_s == pytest.approx(10.0)



def test_a_target_with_other_model_runs_keeps_the_measured_runs_signals_and_band(run):
    target = SpectralTarget([replace(run, window_s=(5.0, 45.0))], signals=("ru_accel_z",),
                            band_of_interest_hz=(1.0, 9.0))
    slower = target.with_model_runs(speed_factor=0.92)
    (c,), (c_slow,) = target.conditions(), slower.conditions()
    assert c_slow.speed_mps == pytest.approx(0.92 * c.speed_mps) and c_slow.duration_s == pytest.approx(40.0)
    (c_short,) = slower.with_model_runs(max_duration_s=10.0).conditions()
    assert c_short.speed_mps == pytest.approx(c_slow.speed_mps) and c_short.duration_s == pytest.approx(10.0)
    assert slower.runs == target.runs and slower.signals == target.signals
    assert slower.band_of_interest_hz == target.band_of_interest_hz


def test_calibrate_and_every_step_of_diagnose_run_the_same_model_runs(run):
    from drillrig.comparison.calibrate import as_target
    from drillrig.comparison.model_pool import ModelPool
    from drillrig.diagnosis.runs import Settings
    from drillrig.diagnosis.selection import DiagnosisProblem
    from drillrig.simulation import Parameters

    long = replace(run, window_s=(5.0, 5.0 + 2 * MODEL_DURATION_CAP_S))
    short = replace(run, run_id="short", speed_mps=1.1, window_s=(5.0, 17.0))
    base = Parameters.load(None)
    calibrated = [c.duration_s for c in as_target([long, short]).conditions()]
    assert calibrated == pytest.approx([12.0, MODEL_DURATION_CAP_S])
    with ModelPool(workers=1, progress=False) as pool:
        engine = DiagnosisProblem(SpectralTarget([long, short]), base, base.priors(), Settings(), pool, [])
        assert [c.duration_s for c in engine.problem.target.conditions()] == calibrated
        # with an effect switched on: the same model runs and the same cache
        on = engine.with_effects([("residue_clumps", {})], engine.problem.priors)
        assert on.problem.conditions == engine.problem.conditions
        assert on.problem._summaries is engine.problem._summaries


@pytest.fixture(scope="module")
def calibrated(run):
    """A small calibration (one parameter, one seed, 8-s model runs) and the problem it was made on."""
    from drillrig.comparison.calibrate import FitProblem, fit
    from drillrig.comparison.model_pool import ModelPool
    from drillrig.simulation import Parameters

    base = Parameters.load(None)
    priors = {k: v for k, v in base.priors().items() if k == "masses.row_unit_kg"}
    pool = ModelPool(workers=1, progress=False)
    problem = FitProblem(SpectralTarget([run], max_duration_s=8.0), base, priors, (0,), pool)
    yield fit(problem), problem
    pool.close()


def test_a_calibration_records_the_model_runs_and_seeds_it_was_fitted_on(calibrated, tmp_path):
    from drillrig.simulation import Parameters

    cal, problem = calibrated
    written = Parameters.load(cal.write(tmp_path / "cal.yaml"))
    record = written.tree["calibration"]
    assert record["seeds"] == [0] and [m["duration_s"] for m in record["model_runs"]] == [8.0]
    assert record["model_runs"][0]["speed_mps"] == pytest.approx(problem.conditions[0].speed_mps)
    assert record["fitted"]["masses.row_unit_kg"]["z"] == pytest.approx(float(cal.z[0]))
    assert record["fitted"]["masses.row_unit_kg"]["sd_z"] == pytest.approx(float(cal.sd_z[0]))


def test_the_model_runs_of_a_point_carry_the_targets_own_unknowns():
    """A reference's fitted ground speed runs its conditions at that speed over the set-speed run's
    distance: what a calibration records as its model runs, so a diagnosis with those values
    holds them fixed on the very runs the calibration ended on."""
    from drillrig.comparison.calibrate import TARGET_KEY, FitProblem, target_priors
    from drillrig.reference.target import ReferenceTarget
    from drillrig.simulation import Parameters

    target = ReferenceTarget("thesis", set="calibration", max_duration_s=20.0)
    priors = target_priors(target)
    key = f"{TARGET_KEY}ground_speed.3.3"
    assert key in priors
    problem = FitProblem(target, Parameters.load(None), priors, (0,), pool=None)
    z = np.zeros(len(problem.keys))
    z[problem.keys.index(key)] = priors[key].to_z(0.9)
    nominal = {c.run_id: c for c in problem.conditions}
    moved = [(c, nominal[c.run_id]) for c in problem.target_at(problem.point(z)).conditions()
             if nominal[c.run_id].speed_mps == pytest.approx(3.3)]
    assert moved
    for at, set_speed in moved:
        assert at.speed_mps == pytest.approx(0.9 * 3.3)
        assert at.speed_mps * at.duration_s == pytest.approx(set_speed.speed_mps * set_speed.duration_s, rel=0.02)

def test_diagnose_takes_a_calibration_as_it_is_only_on_the_model_runs_it_was_fitted_on(calibrated, tmp_path, run):
    from drillrig.comparison.calibrate import FitProblem, given_calibration
    from drillrig.simulation import Parameters

    cal, problem = calibrated
    written = Parameters.load(cal.write(tmp_path / "cal.yaml"))
    same = FitProblem(problem.target, written, problem.priors, problem.seeds, problem.pool)
    taken = given_calibration(same)
    assert "used as it is" in taken.warnings[0] and taken.n_simulations == 0
    assert taken.z == pytest.approx(cal.z, abs=1e-5) and taken.sd_z == pytest.approx(cal.sd_z, rel=1e-6)
    # other model runs (10 s instead of 8): other terrain realisations, so the baseline is refitted there
    longer = FitProblem(SpectralTarget([run], max_duration_s=10.0), written, problem.priors, problem.seeds,
                        problem.pool)
    refitted = given_calibration(longer)
    assert refitted.n_simulations > 0 and "refitted from its values" in refitted.warnings[0]
    assert "8 s at" in refitted.warnings[0] and "these tests run 10 s at" in refitted.warnings[0]
    # other seeds, and a parameter set that records no calibration, are refitted too
    other_seeds = FitProblem(problem.target, written, problem.priors, (1,), problem.pool)
    assert "terrain seeds [0]" in given_calibration(other_seeds).warnings[0]
    plain = FitProblem(problem.target, Parameters.load(None), problem.priors, problem.seeds, problem.pool)
    assert "records no calibration" in given_calibration(plain).warnings[0]


@pytest.mark.parametrize("command", ["calibrate", "diagnose"])
def test_the_commands_cap_the_model_runs_as_the_python_api_does(command):
    from drillrig.cli import build_parser
    from drillrig.diagnosis.runs import Settings

    args = build_parser([command, "run.h5"]).parse_args([command, "run.h5"])
    assert args.max_duration == Settings().max_duration_s == MODEL_DURATION_CAP_S
    assert not hasattr(args, "calibration_duration")


def test_a_signal_a_runs_processing_left_out_is_left_out_of_the_fit_with_why(dead_channel_run):
    from drillrig.comparison.settings import SUMMARY_SIGNALS
    from drillrig.utils.errors import DrillrigError

    dead = load_run(dead_channel_run({"loadcell_pw": "rail"})[1])      # raw: processed in memory
    why = "its channel loadcell_pw is dead: every sample is 0.025 V/V"
    assert dead.left_out["pw_force"].startswith(why) and "pw_force" not in dead.spectrum.psd
    with pytest.warns(UserWarning, match=rf"pw_force left out of the fit: processing left it out of run \({why}"):
        target = SpectralTarget([dead])
    assert target.signals == tuple(s for s in SUMMARY_SIGNALS if s != "pw_force")
    with pytest.raises(DrillrigError, match=rf"run lacks pw_force: processing left it out \({why}.*Leave them out: "
                                            rf"--signals ru_accel_z"):
        SpectralTarget([dead], signals=("ru_accel_z", "pw_force"))


def test_a_raw_runs_replicates_are_reduced_as_the_run_itself_was(tmp_path):
    """A simulation reduced for a raw run (:class:`FieldlikeSummary`) gives the spectrum that the run's own
    route gives the same simulation written as a measurement — its instrument, its calibration errors,
    the processing that :func:`load_run` applies to a raw file — and the errors it is given are the
    ones carried: a 25 % gain on the row-unit accelerometer is 1.25² the power there, and no other
    signal moves."""
    from drillrig.comparison.targets import FieldlikeSummary, WelchSummary, recorded_raw
    from drillrig.datasets.fieldlike import ChannelError, write_fieldlike_run
    from drillrig.simulation import Conditions, simulate

    sim = simulate(Conditions(2.2, 5500.0, 25.0, duration_s=16.0, seed=5))
    errors = {"ru_accel_z": ChannelError(0.25, 0.1), "loadcell_pw": ChannelError(-0.02, 3.0)}
    measured = load_run(write_fieldlike_run(tmp_path / "measured.h5", sim, errors=errors))
    assert recorded_raw(measured) and not recorded_raw(replace(measured, path=""))
    s, signals = measured.spectrum, ("ru_accel_z", "sf_accel_z", "pw_force")

    def reduced(errs):
        welch = WelchSummary(signals, s.resolution_hz, s.overlap, s.window, slice(None))
        return FieldlikeSummary(measured.path, tuple(errs.items()), welch)(sim)

    want = np.array([s.psd[k] for k in signals])
    np.testing.assert_allclose(reduced(errors), want, rtol=1e-6)
    without = reduced({**errors, "ru_accel_z": ChannelError(0.0, 0.1)})
    band = (s.frequency_hz > 0.5) & (s.frequency_hz < 15.0)
    assert np.median(want[0, band] / without[0, band]) == pytest.approx(1.25 ** 2, rel=0.02)
    np.testing.assert_allclose(without[1:], want[1:], rtol=1e-6)
