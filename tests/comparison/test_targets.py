"""The spectral target: which model runs stand for the measured ones."""
from dataclasses import replace

import pytest

from drillrig.comparison.settings import CALIBRATION_DURATION_CAP_S, MODEL_DURATION_CAP_S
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


def test_diagnose_fits_the_baseline_on_short_model_runs_and_tests_the_candidates_on_long_ones(run):
    from drillrig.comparison.diagnose import Settings, _Engine
    from drillrig.comparison.engine import ModelPool
    from drillrig.simulation import Parameters

    long = replace(run, window_s=(5.0, 5.0 + 2 * MODEL_DURATION_CAP_S))
    short = replace(run, run_id="short", speed_mps=1.1, window_s=(5.0, 5.0 + CALIBRATION_DURATION_CAP_S / 2))
    base = Parameters.load(None)
    with ModelPool(workers=1, progress=False) as pool:
        engine = _Engine(SpectralTarget([long, short]), base, base.priors(), Settings(), pool, [])
        tested = [c.duration_s for c in engine.problem.target.conditions()]
        fitted = [c.duration_s for c in engine.fitting.target.conditions()]
        assert tested == pytest.approx([CALIBRATION_DURATION_CAP_S / 2, MODEL_DURATION_CAP_S])
        assert fitted == pytest.approx([CALIBRATION_DURATION_CAP_S / 2, CALIBRATION_DURATION_CAP_S])
        # with an effect switched on both keep their lengths, and each its own cache
        on = engine.with_effects([("residue_clumps", {})], engine.problem.priors)
        assert [c.duration_s for c in on.fitting.target.conditions()] == fitted
        assert on.fitting._summaries is engine.fitting._summaries
        assert on.problem._summaries is engine.problem._summaries is not engine.fitting._summaries
        # runs no longer than the calibration's cap: one problem, one cache
        both_short = _Engine(SpectralTarget([short]), base, base.priors(), Settings(), pool, [])
        assert both_short.fitting is both_short.problem


def test_calibrate_alone_caps_its_model_runs_at_the_calibration_length(run):
    from drillrig.comparison.calibrate import as_target

    long = replace(run, window_s=(5.0, 5.0 + 2 * MODEL_DURATION_CAP_S))
    assert [c.duration_s for c in as_target([long]).conditions()] == pytest.approx([CALIBRATION_DURATION_CAP_S])
    assert [c.duration_s for c in as_target([long], max_duration_s=30.0).conditions()] == pytest.approx([30.0])


@pytest.mark.parametrize("command", ["calibrate", "diagnose"])
def test_the_commands_cap_the_model_runs_as_the_python_api_does(command):
    from drillrig.cli import build_parser
    from drillrig.comparison.diagnose import Settings

    args = build_parser([command, "run.h5"]).parse_args([command, "run.h5"])
    if command == "diagnose":
        assert args.max_duration == Settings().max_duration_s == MODEL_DURATION_CAP_S
        assert args.calibration_duration == Settings().calibration_duration_s == CALIBRATION_DURATION_CAP_S
    else:
        assert args.max_duration == CALIBRATION_DURATION_CAP_S
