"""The plumbing of ``drillrig demo`` (the demo itself runs minutes and is not part of the suite):
the hidden field it makes, the error it reports per run, the table it prints."""
import pytest

from drillrig import demo
from drillrig.hidden_data import read_truth
from drillrig.runfile import open_run


@pytest.fixture(scope="module")
def field(tmp_path_factory):
    d = tmp_path_factory.mktemp("demo") / "field"
    return d, demo.make_field(d, steady_s=10.0, workers=2)


def test_the_field_hides_an_effect_on_a_nuisance_machine_and_its_runs_say_neither(field):
    d, runs = field
    assert [open_run(r).meta["speed_mps"] for r in runs] == [1.1, 2.2, 3.3, 4.4]
    truth = read_truth(d)
    assert truth["effect"] == demo.HIDDEN_EFFECT[0]
    assert {k: v["relative"] for k, v in truth["nuisance"].items()} == demo.NUISANCE
    assert max(abs(v) for v in demo.NUISANCE.values()) == pytest.approx(0.10)
    assert demo.HIDDEN_EFFECT[0] not in repr(dict(open_run(runs[0]).meta))
    # a second call finds the field made and leaves it alone
    stamp = runs[0].stat().st_mtime_ns
    assert demo.make_field(d, steady_s=10.0, workers=1) == runs
    assert runs[0].stat().st_mtime_ns == stamp


def test_the_error_per_run_is_the_mean_lsd_of_the_key_signals_over_fresh_seeds(field, tmp_path):
    run = field[1][1]
    errors = demo.summary_errors([run], tmp_path / "sims", workers=1)
    row = errors["field_2p2mps"]
    assert set(row) == {*demo.KEY_SIGNALS, "mean"}
    assert row["mean"] == pytest.approx(sum(row[s] for s in demo.KEY_SIGNALS) / 4)
    assert 0 < row["mean"] < 20
    assert open_run(run).processed is None           # the raw run was processed in memory only
    assert len(list((tmp_path / "sims").rglob("*.h5"))) == len(demo.CHECK_SEEDS)


def test_the_table_says_on_how_many_runs_the_error_fell():
    cols = {"baseline model": {"a": {"mean": 4.0}, "b": {"mean": 3.0}},
            "calibrated + effect": {"a": {"mean": 2.0}, "b": {"mean": 3.5}}}
    text = demo.error_table(cols)
    assert "4.00 dB" in text and "2.00 dB" in text
    assert "the error fell on 1 of 2 runs" in text
