"""drillrig diagnose on field-like datasets with a hidden effect (issue 5 §3, §4).

The datasets are the simulator with one effect switched on, played back as raw field runs
(drillrig.fieldlike) on terrain seeds the diagnosis never uses; the truth is read from
truth.json only to check the answer.  Simulation-heavy: short simulated windows, candidate
subsets where a test is about one effect, one diagnosis per dataset shared by its tests.
"""
import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from drillrig.cli import main
from drillrig.fieldlike import write_fieldlike_run
from drillrig.comparison.diagnose import default_candidates, diagnose, load_run
from drillrig.hidden_data import (HIDDEN_DATASETS, HiddenDataset, dataset_complete, dataset_runs, read_truth,
                                  write_hidden_dataset)
from drillrig.simulation import Conditions, simulate

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data"
FAST = dict(max_duration_s=15.0, grid_points=4, refine_evaluations=0, seeds=(0, 1))
REFINED = {"hidden_a": 1, "hidden_b": 1}   # the refinement step is exercised on the two effect datasets
PLUGIN = "plugin_effect:PackerWheelRunout"
CANDIDATES = {
    "hidden_a": ("residue_clumps", "stone_impacts", "furrow_soil_strength", "furrow_smoothing"),
    "hidden_b": ("furrow_soil_strength", "residue_clumps", "furrow_smoothing", "coulomb_friction"),
}


@pytest.fixture(scope="session")
def datasets(tmp_path_factory):
    """A private copy of each hidden dataset (made here if ``make sample-data`` has not run)."""
    root = tmp_path_factory.mktemp("hidden")
    made = {}

    def get(name):
        if name not in made:
            spec = next(s for s in HIDDEN_DATASETS if s.name == name)
            if dataset_complete(SAMPLE / name, spec):
                shutil.copytree(SAMPLE / name, root / name)
            else:
                write_hidden_dataset(root, spec)
            made[name] = root / name
        return made[name]

    return get


@pytest.fixture(scope="session")
def diagnosis(datasets):
    cache = {}

    def get(name, candidates):
        key = (name, candidates)
        if key not in cache:
            cache[key] = diagnose(dataset_runs(datasets(name)), candidates,
                                  **{**FAST, "refine_evaluations": REFINED.get(name, 0)})
        return cache[key]

    return get


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hidden_a", "hidden_b"])
def test_the_hidden_effect_is_ranked_first_significant_and_lowers_every_run(name, datasets, diagnosis):
    truth = read_truth(datasets(name))
    d = diagnosis(name, CANDIDATES[name])
    first = d.ranking[0]
    assert first.effect == truth["effect"], d.table()
    assert first.significant and not first.suspect, d.table()
    assert d.best is first
    assert all(a < b for a, b in zip(first.after_per_run_db, first.before_per_run_db)), d.table()
    assert first.improvement_db > d.baseline["run_to_run_db"]


@pytest.mark.slow
def test_the_fitted_parameters_land_near_the_hidden_ones(datasets, diagnosis):
    a = diagnosis("hidden_a", CANDIDATES["hidden_a"]).ranking[0]
    assert 0.5 < a.params["clumps_per_m"] / read_truth(datasets("hidden_a"))["params"]["clumps_per_m"] < 2.0
    b = diagnosis("hidden_b", CANDIDATES["hidden_b"]).ranking[0]
    assert b.params["packer_amplitude"] == pytest.approx(read_truth(datasets("hidden_b"))["params"]
                                                         ["packer_amplitude"], abs=0.15)


@pytest.mark.slow
def test_on_the_control_no_candidate_is_significant(datasets, diagnosis):
    assert read_truth(datasets("hidden_control"))["effect"] is None
    d = diagnosis("hidden_control", None)
    assert {c.effect for c in d.ranking} >= set(CANDIDATES["hidden_a"]) | set(CANDIDATES["hidden_b"])
    assert not [c.effect for c in d.ranking if c.significant], d.table()
    assert d.best is None
    assert "No candidate" in d.sentences()[-1]


@pytest.mark.slow
def test_the_furrow_peak_is_a_spatial_input_and_the_broadband_excess_grows_with_speed(diagnosis):
    d = diagnosis("hidden_a", CANDIDATES["hidden_a"])
    furrow = [p for p in d.peaks if p["signal"] == "ru_accel_z" and p["kind"] == "speed_proportional"
              and (p.get("matches") or {}).get("length") == "furrow spacing along travel"]
    assert furrow and len(furrow[0]["runs"]) >= 3
    assert furrow[0]["wavelength_m"] == pytest.approx(0.36, rel=0.1)
    ru = next(b for b in d.broadband if b["signal"] == "ru_accel_z")
    assert ru["grows_with_speed"] and ru["slope_db_per_mps"] > 0      # residue clumps: more at speed


@pytest.mark.slow
def test_a_user_plugin_effect_hidden_in_a_dataset_is_found(tmp_path):
    spec = HiddenDataset("hidden_plugin", PLUGIN, {"runout_m": 0.008}, first_seed=9400)
    runs = write_hidden_dataset(tmp_path, spec, steady_s=20.0)
    assert PLUGIN not in default_candidates()       # named by import path: the user's, not drillrig's
    d = diagnose(runs, [PLUGIN, "residue_clumps", "furrow_soil_strength"], **{**FAST, "refine_evaluations": 1})
    assert d.ranking[0].effect == PLUGIN and d.ranking[0].significant, d.table()
    assert all(a < b for a, b in zip(d.ranking[0].after_per_run_db, d.ranking[0].before_per_run_db))


def test_a_raw_run_is_processed_and_its_raw_data_left_alone(tmp_path):
    res = simulate(Conditions(1.1, 5500.0, 25.0, duration_s=12.0, seed=9500))
    path = write_fieldlike_run(tmp_path / "run.h5", res, run_id="raw", seed=1)
    with h5py.File(path) as h:
        raw = h["raw/ru_accel_z"][:]
        assert "processed" not in h
    run = load_run(path)
    with h5py.File(path) as h:
        assert np.array_equal(h["raw/ru_accel_z"][:], raw)
        assert "processed" in h and "psd" in h["analysis"]
    assert run.speed_mps == 1.1 and 10.0 < run.duration_s <= 12.0


@pytest.mark.slow
def test_the_command_prints_the_ranking_and_writes_json_and_a_report(datasets, tmp_path, capsys):
    runs = [str(p) for p in dataset_runs(datasets("hidden_a"))]
    out_json, report = tmp_path / "d.json", tmp_path / "report"
    assert main(["diagnose", *runs, "--effects", "residue_clumps", "--grid", "3",
                 "--max-duration", "10", "--json", str(out_json), "--report", str(report)]) == 0
    text = capsys.readouterr().out
    assert "residue_clumps" in text and "before → after" in text and "diagnosis:" in text
    d = json.loads(out_json.read_text())
    assert [r["effect"] for r in d["ranking"]][0] == "residue_clumps"
    for row in d["ranking"]:
        assert {"effect", "params", "error_before_db", "error_after_db", "significant", "suspect"} <= set(row)
        assert row["error_after_db"] <= row["error_before_db"] + 1.0
    assert d["peaks"] and {"signal", "kind", "runs"} <= set(d["peaks"][0])
    assert (report / "index.html").exists() and (report / "diagnose_ru_accel_z.png").stat().st_size > 1000
    assert "drillrig compare" in text   # the next step is printed
