"""The spectral target: which model runs stand for the measured ones."""
from dataclasses import replace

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



@pytest.mark.parametrize("command", ["calibrate", "diagnose"])
def test_the_commands_cap_the_model_runs_as_the_python_api_does(command):
    from drillrig.cli import build_parser
    from drillrig.comparison.diagnose import Settings

    args = build_parser([command, "run.h5"]).parse_args([command, "run.h5"])
    assert args.max_duration == Settings().max_duration_s == MODEL_DURATION_CAP_S
